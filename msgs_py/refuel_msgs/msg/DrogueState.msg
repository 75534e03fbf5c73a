# Hose-drogue state published by the drogue node once per lockstep step.

std_msgs/Header header                # [-] stamp: sim time of the state; frame_id: "map"
uint64 step                           # [-] lockstep step index this state belongs to
uint64 run_id                         # [-] identity of the launch this message belongs to (random per launch; 0: outside any launch)

geometry_msgs/Point position_map_m    # [m, map ENU] drogue (capture plane centre) position
geometry_msgs/Vector3 velocity_map_mps  # [m/s, map ENU] drogue inertial velocity
float64 tension_attach_n              # [N, along the first link] hose tension at the tanker attach point
geometry_msgs/Point[] hose_points_map_m  # [m, map ENU] lumped-mass positions, attach point first, drogue last
bool engaged                          # [-] true while the probe is latched in the drogue
bool valid                            # [-] false when there is no drogue state this step (a measurement that could not be formed): the numbers above are zero and must not be used
