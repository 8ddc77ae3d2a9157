# The planner's output for one planning cycle.
# header.stamp = the cycle's planning time; header.frame_id = "map".
std_msgs/Header header
# Which objective/policy produced this plan (e.g. "ilie_welch_2012", "static", "pss_2008", "mi_2010").
string policy
Agency[] agencies
CameraPlan[] plans
# Value of the objective for the chosen plans; for the Ilie-Welch metric, m (smaller is better).
float64 metric
float64 horizon_s
uint8 SEARCH_HEURISTIC=0
uint8 SEARCH_SELECTIVE=1
uint8 SEARCH_EXHAUSTIVE=2
uint8 SEARCH_NONE=255
uint8 search_mode_requested
uint8 search_mode_used
# True when the per-cycle time budget forced a cheaper search mode than requested.
bool budget_fallback
# True when the global assignment (agencies + camera assignment) ran this cycle.
bool global_assignment_ran
uint32 plans_evaluated
# Wall-clock compute time of this cycle, s.
float64 compute_time_s
