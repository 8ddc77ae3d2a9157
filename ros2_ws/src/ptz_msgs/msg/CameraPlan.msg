# One camera's plan over the planning horizon: a sequence of planning steps.
string camera_id
string agency_id
PlanStep[] steps
