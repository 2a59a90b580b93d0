# Forces at the four ball joints and the internal (self-cancelling) part of the axis forces (SI, world frame).

std_msgs/Header header                # frame_id = world
uint64 sequence                       # counts up by one per message from 0: gaps in a recording are lost messages
string[] positioners                  # positioner_<i>
geometry_msgs/Vector3[] force         # N, force on the part at each ball joint
float64[] axis_force                  # N, 12 axis drive forces, order positioner_1_x .. positioner_4_z
float64[] min_norm_axis_force         # N, W+ P for the same motion: the force a perfectly synchronous cell would see
float64[] internal_force              # N, axis_force - min_norm_axis_force (lies in the null space of W)
float64 peak_internal_force           # N, max |internal_force|
