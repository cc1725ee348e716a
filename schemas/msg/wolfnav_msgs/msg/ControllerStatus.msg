# What the controller did with the last scan and why.
std_msgs/Header header  # stamp = the scan it answers
string controller       # idwa | dwa
string status           # ok | no_admissible | goal_reached | no_plan | no_goal | stale_input | recovering | stuck
string reason
float64 v
float64 w
uint32 local_goal_index
bool replan_requested
uint32 candidates
uint32 admissible
float64 xi              # adaptive speed weight (formula 29)
float64 min_obs_m       # formula 27
string[] critic_names
float64[] critic_scores # the winner's weighted score per critic
