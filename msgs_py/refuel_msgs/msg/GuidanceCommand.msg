# Rendezvous guidance command [psi_dot, theta_dot, a] from the SAC policy.

std_msgs/Header header                # [-] stamp: sim time of the command; frame_id: "map"
uint64 step                           # [-] lockstep step index this command answers
uint64 run_id                         # [-] identity of the launch this message belongs to (random per launch; 0: outside any launch)
float64 psi_dot_radps                 # [rad/s, NED] commanded flight-path heading rate, clockwise from north positive
float64 theta_dot_radps               # [rad/s, NED] commanded flight-path climb-angle rate, nose up positive
float64 accel_mps2                    # [m/s^2, along the velocity] commanded longitudinal acceleration
