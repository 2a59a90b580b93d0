# Heartbeat and state of one axis driver, published at its loop rate.

uint8 IDLE=0        # holding position, no trajectory
uint8 FOLLOWING=1   # executing a trajectory
uint8 STOPPING=2    # decelerating along the path after a stop request
uint8 HOLDING=3     # stopped after a fault or a stop; needs a new trajectory

std_msgs/Header header
uint64 sequence           # counts up by one per message from 0: gaps in a recording are lost messages
string positioner          # positioner_<i>
uint8 state
string message             # why the state was entered
float64 trajectory_time    # s since the trajectory start, -1 without trajectory
float64 longest_silence    # s: the longest current silence of a watched signal (peer heartbeats, force feed), on this driver's running time
