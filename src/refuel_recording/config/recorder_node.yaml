# Parameters of the recorder node (refuel_bringup/recorder_node.py, RecorderParams).
# python -m refuel_recording.node --ros-args --params-file recorder_node.yaml
recorder_node:
  ros__parameters:
    output: ""                 # bag folder to create; "" = bags/recording_<UTC time> in the cwd
    record_all: true           # every discovered topic ...
    topics: []                 # ... or only these (fully qualified names)
    exclude_topics: [/rosout, /parameter_events]
    discovery_period_s: 0.2    # graph polling for new publishers [s]
    compression: none          # chunk compression: none, lz4, zstd
    chunk_size_bytes: 786432   # 768 KiB, the MCAP C++ writer's default
    flush_period_s: 1.0        # chunk in progress written at least this often [s]
    keep_all: true             # unbounded reader history: no sample lost under bursts
    queue_depth: 1000          # keep-last depth when keep_all is false [samples]
    batch_size: 1024           # samples taken per topic per executor iteration
    duration_s: 0.0            # stop after this long [s]; 0 = until SIGINT/SIGTERM
    max_messages: 0            # stop after this many messages; 0 = no limit
