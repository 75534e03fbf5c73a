# Mode-switch state, published by the mode switch once per lockstep step.

uint8 MODE_RENDEZVOUS=0               # [-] SAC guidance flies the receiver towards the drogue
uint8 MODE_DOCKING=1                  # [-] adaptive MPC flies the probe into the drogue
uint8 MODE_CONTACT=2                  # [-] probe captured by the drogue
uint8 MODE_BREAKAWAY=3                # [-] a safety limit was broken; receiver backs away

std_msgs/Header header                # [-] stamp: sim time of the decision; frame_id: "map"
uint64 step                           # [-] lockstep step index of the decision
uint64 run_id                         # [-] identity of the launch this message belongs to (random per launch; 0: outside any launch)
uint8 mode                            # [-] one of the MODE_* constants above
string active_controller              # [-] name of the controller whose command is forwarded to the plant
float64 range_m                       # [m, map ENU] distance from the probe tip to the drogue; -1 when unknown (no valid drogue or probe state)
string reason                         # [-] human-readable reason for the last mode change
