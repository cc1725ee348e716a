# Ground-truth run state from the simulator, published with every scan.
std_msgs/Header header
uint32 collisions
string last_contact     # obstacle index or "wall", empty if none
bool goal_reached
float64 distance_to_goal_m
float64 clearance_m
uint32 ignored_commands # non-finite cmd_vel
uint32 lockstep_misses  # control ticks whose cmd_vel did not arrive in time
bool watchdog_active
bool running            # false while waiting for the first plan in lockstep
