# Discrete docking event: contact, miss at the capture plane, or breakaway.

uint8 KIND_CONTACT=0                  # [-] probe tip crossed the capture plane inside the capture radius
uint8 KIND_MISS=1                     # [-] probe tip crossed the capture plane outside the capture radius
uint8 KIND_BREAKAWAY=2                # [-] mode switch commanded a breakaway

std_msgs/Header header                # [-] stamp: sim time of the event; frame_id: "map"
uint64 step                           # [-] lockstep step index of the event
uint64 run_id                         # [-] identity of the launch this message belongs to (random per launch; 0: outside any launch)
uint8 kind                            # [-] one of the KIND_* constants above
bool success                          # [-] true if the docking criteria (radius and closure speed) are met
float64 miss_distance_m               # [m, tanker frame] radial probe-to-drogue distance in the capture plane
float64 closure_speed_mps             # [m/s, tanker frame X] probe closure speed along the tanker's track
geometry_msgs/Vector3 miss_tanker_m   # [m, tanker frame X fwd, Y left, Z up] probe tip minus drogue centre
string reason                         # [-] human-readable cause (limit broken, criteria met or missed)
