# Receiver aircraft state published by the sim node once per lockstep step.
# Units are SI; every field names its frame. map is ENU (REP-103/105), bodies are FLU.
# Euler angles and surface deflections keep the flight-dynamics conventions (NED/FRD, JSBSim).

std_msgs/Header header                # [-] stamp: sim time of the state; frame_id: "map"
uint64 step                           # [-] lockstep step index this state belongs to
uint64 run_id                         # [-] identity of the launch this message belongs to (random per launch; 0: outside any launch)

geometry_msgs/Point position_map_m    # [m, map ENU] centre of gravity position, z = altitude
geometry_msgs/Vector3 velocity_map_mps  # [m/s, map ENU] inertial velocity of the centre of gravity
geometry_msgs/Quaternion orientation_map  # [-, FLU body in map ENU] unit quaternion, body-to-map rotation
geometry_msgs/Vector3 body_rates_flu_radps  # [rad/s, body FLU] angular velocity of the body w.r.t. inertial space

float64 airspeed_mps                  # [m/s, air-relative] true airspeed at the centre of gravity
float64 alpha_rad                     # [rad, body FRD] angle of attack, positive nose up relative to the air
float64 beta_rad                      # [rad, body FRD] sideslip angle, positive with air from the right

float64 roll_rad                      # [rad, FRD body in NED] aerospace 3-2-1 Euler roll, right wing down positive
float64 pitch_rad                     # [rad, FRD body in NED] aerospace 3-2-1 Euler pitch, nose up positive
float64 yaw_rad                       # [rad, FRD body in NED] aerospace 3-2-1 Euler yaw, clockwise from north

float64 elevator_rad                  # [rad, JSBSim sign] actual elevator position, trailing edge down positive
float64 aileron_rad                   # [rad, JSBSim sign] actual aileron position, JSBSim left-aileron convention
float64 rudder_rad                    # [rad, JSBSim sign] actual rudder position, JSBSim sign convention
float64 throttle                      # [-, 0..1] actual throttle position

geometry_msgs/Vector3 wind_map_mps    # [m/s, map ENU] air-mass velocity at the centre of gravity (wake + turbulence)
geometry_msgs/Point probe_tip_map_m   # [m, map ENU] refuelling probe tip position
