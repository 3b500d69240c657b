# Default parameters of traffic_node: the values it declares (a test keeps them equal).
#   ros2 run vload_ros traffic_node --ros-args --params-file \
#     $(ros2 pkg prefix vload_ros)/share/vload_ros/config/traffic_node.yaml
# Every parameter is read-only (set at start-up); units in brackets. docs/traffic_node.md
# explains them; the traffic itself (lanes, classes, arrivals) is traffic_file (docs/traffic.md).
/**/traffic_node:
  ros__parameters:
    # traffic description (YAML, docs/traffic.md); a relative path is looked for in the working directory, then in share/vload_ros/config
    traffic_file: 'traffic_example.yaml'
    # seed of every random draw of the traffic (-1: the file's seed) [-]
    seed: -1
    # topic: the road of road/profile (roughness_node), as vehicle_node; spec: the road spec of `road`, else the traffic file's road
    road_source: 'topic'
    # road spec as vload-sim --road takes it, for road_source spec ('': the traffic file's road)
    road: ''
    # integration step (fixed) [s]
    dt: 0.001
    # CPU core the real-time tick thread is pinned to (-1: not pinned); a pinned thread wakes with warmer caches [-]
    tick_cpu: -1
    # real-time tick thread: SCHED_FIFO priority 1..99 (needs CAP_SYS_NICE or an rtprio limit; 0: normal scheduling) [-]
    tick_priority: 0
    # real time: hold a PM QoS request of this wake-up latency on /dev/cpu_dma_latency while the node runs (keeps every core out of deep idle states; needs write access; -1: leave the system alone) [us]
    cpu_dma_latency: -1
    # most steps integrated in one tick (catch-up bound) [-]
    max_steps_per_tick: 200
    # lag behind the clock beyond which steps are skipped [s]
    max_lag: 1.0
    # unilateral: a tyre leaves the road when its force would turn negative; bonded: the linear model (a force <= 0 only flagged)
    tyres: 'unilateral'
    # history depth of the load topics [-]
    qos_depth: 1000
    # publish preserialized CDR bytes (checked at start-up against rclpy; a mismatch falls back to plain messages with a warning); false: plain rclpy messages
    fast_publish: true
    # tick rate, rounded to a whole number of steps per tick (real time: at most max_steps_per_tick); contact/loads is published for every step [Hz]
    publish_rate: 1000.0
    # frame of contact/loads (and of the per-vehicle topics)
    road_frame: 'road'
    # reliability of contact/loads (and of the per-vehicle topics): reliable (every sample delivered; matches every subscriber) or best_effort (only best-effort subscribers match; samples may be lost)
    qos_reliability: 'reliable'
    # also publish vehicles/v<id>/contact/<wheel>/wrench and point per vehicle, as vehicle_node does (publishers made as a vehicle enters and destroyed as it leaves; costly for large fleets)
    per_vehicle_topics: false
    # lockstep (use_sim_time): compute the steps in a second process while the node publishes (two cores); real time and per_vehicle_topics always compute in the node
    worker_process: true
