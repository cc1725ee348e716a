# The planner's answer to the latest goal: why a plan exists or why it does not.
std_msgs/Header header
string planner          # gsgwo | gwo | pso
string status           # ok | start_outside_map | goal_outside_map | start_occupied | goal_occupied | no_map | unreachable | no_feasible_path | no_goal | no_pose | declined
string reason           # human-readable detail
bool feasible
uint32 plan_id          # increments with every published plan
float64 length_m
float64 fitness
float64 time_ms
