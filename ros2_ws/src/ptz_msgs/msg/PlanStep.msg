# One planning step of a camera plan (Ilie & Welch 2012, section 4.1): a transition
# to `setting` starting at transition_start, then a dwell (capture) from dwell_start to dwell_end.
PtzSetting setting
builtin_interfaces/Time transition_start
builtin_interfaces/Time dwell_start
builtin_interfaces/Time dwell_end
# The agency this step captures; empty for a survey of an entry zone or a static policy.
string agency_id
uint8 PURPOSE_CAPTURE=0
uint8 PURPOSE_SURVEY=1
uint8 PURPOSE_PARK=2
uint8 purpose
