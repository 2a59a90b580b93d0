# Progress of the merge being executed.

uint8 IDLE=0
uint8 ALIGNING=1
uint8 DOCKING=2
uint8 STOPPING=3
uint8 STOPPED=4
uint8 SUCCEEDED=5
uint8 FAILED=6

std_msgs/Header header
uint8 phase
builtin_interfaces/Time start_time  # the trajectories' common start
float64 duration            # s of planned motion (alignment and docking)
float64 progress            # 0..1 of planned motion time
float64 position_error      # m, |p_measured - p_planned| of the part
float64 orientation_error   # rad, geodesic angle between measured and planned attitude
float64 peak_internal_force # N, max |internal axis force| so far
string message
