# The demo graph: refuel_graph's talker and listener, and the recorder writing every topic to
# bags/. Run it with `refuel launch src/refuel_bringup/config/demo_launch.yaml --duration-s 10`
# (or until Ctrl-C), then `refuel bag info bags/demo_...`.
launch:
  name: demo
  ready_timeout_s: 30.0
  stop_timeout_s: 5.0
  wait_for_topics: [/chatter]
  nodes:
    - name: talker
      module: refuel_graph.demo
      args: [talker]
      params_file: demo_talker.yaml
    - name: listener
      module: refuel_graph.demo
      args: [listener]
    - name: recorder_node
      module: refuel_recording.node
      params_file: package://refuel_recording/recorder_node.yaml
      parameters:
        record_all: true
