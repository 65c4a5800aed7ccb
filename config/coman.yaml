# lwl2_ros node parameters for COMAN (IIT/ADVR, upper body), in the ROS 2 params layout.
#   ros2 run lwl2_ros <node> --ros-args --params-file config/coman.yaml
#   python -m lwl2_ros.nodes.<node> --ros-args --params-file config/coman.yaml
# Types, bounds and descriptions are declared in the nodes (`ros2 param describe <node> <name>`); a bad value
# is refused at start-up with the reason. Empty lists (e.g. skeleton.joints: []) cannot be typed in YAML:
# leave such parameters out to keep their defaults.
# Safety parameters (limits, tolerances, check switches, watchdog times) are read-only at run time: change them
# here and restart the node.

mocap_player:
  ros__parameters:
    source: humanoid3d_punch        # skeleton bag, BVH or DeepMimic file, or DeepMimic clip name
    bag_topic: /mocap/skeleton
    topic: /mocap/skeleton
    rate: 1.0                       # playback speed factor
    loop: true
    max_loops: 0                    # 0 = no limit
    restamp: true                   # bags: stamp frames with the publish time
    publish_clock: false
    include_hips: true
    frame_id: world
    start_delay_s: 0.0
    wait_for_subscribers: 0
    wait_timeout_s: 10.0
    match_settle_s: 1.0             # after the match: the subscribers match the player on their side too
    diagnostics_period_s: 1.0

retargeter:
  ros__parameters:
    robot: coman
    method: lwl2                    # lwl2 or ik
    model_dir: ""                   # "" = models/coman/lwl2
    fallback_to_ik: false           # true: the IK retargeter when no model folder exists (never on a bad model)
    k_max: 3
    kernel: inverse_distance        # inverse_distance, gaussian or uniform
    knn_eps: 1.0                    # approximate k-NN (0 = exact); see the README
    fit: linear                     # linear: locally weighted linear fit first; average: the paper's blends only
    k_fit: 24                       # neighbours of the linear fit
    ridge: 0.1                      # slope regularisation of the linear fit
    refine_iterations: 2            # most Gauss-Newton steps towards the joint-of-interest targets (0 = off)
    refine_posture: 0.03            # pull of the refinement back to the LWL² pose
    refine_box: 0.8                 # refined target within 0.8 x velocity limits x frame interval of the last
    skeleton.hip_joints: [r_hip, l_hip]
    stamp_reset_s: 1.0              # stamps never order or drop frames; odd ones are counted (`stamp`)
    future_stamp_s: 0.5
    # allowed_frame_ids and plausibility.* (bone lengths, body scale, distance from the origin): the defaults
    # of lwl2_ros/core/robot/plausibility.py; set them here for another capture setup (read-only: restart to change)
    diagnostics_period_s: 1.0

transition_planner:
  ros__parameters:
    robot: coman
    control_period_s: 0.008         # command period [s] (0 = the robot's, robot.yaml)
    velocity_scale: 0.85            # of the URDF velocity limits: 15% headroom for transport jitter to the robot
    acceleration: 40.0              # [rad/s^2]
    lookahead_steps: 4              # straight-line check ahead of the robot [control steps]; 0 = whole line
    model_dir: ""
    pose_graph: ""                  # "" = <model_dir>/pose_graph.npz when present, "none" = straight lines only
    start_tolerance_rad: 0.02
    future_stamp_s: 0.5             # a target stamp this far ahead of the clock is counted (never refused)
    resync_window_s: 0.05           # repeats of a held command within this time after re-planning: in flight
    merge_window_s: 0.0015          # leave a periodic command out when the next target is due within this [s]
    dropout_s: 0.1                  # no target this long: hold (brake, then zero-velocity commands) [s]
    ease_after_s: 2.0               # held this long: ease to safe_pose ([] = the neutral pose) [s]
    ease_velocity_scale: 0.2        # fraction of the velocity limits for easing
    diagnostics_period_s: 1.0

collision_guard:
  ros__parameters:
    robot: coman
    control_period_s: 0.008
    velocity_scale: 0.85            # of the URDF velocity limits: 15% headroom for transport jitter to the robot
    max_step_periods: 1.0
    jitter_s: 0.001                 # velocity gate: two commands D s apart move at most vmax x (D + jitter_s)
    pace_max_s: 0.05                # an early command (jitter, a burst held up on the way) waits its turn
    require_joint_states: true
    start_tolerance_rad: 0.05
    republish_on_reject: true       # a refusal holds: a fresh zero-velocity hold, at most one per period
    markers_period_s: 0.1           # /lwl2/capsules at most 10 Hz (0 = off)
    markers_frame: ""               # "" = the robot's base link
    diagnostics_period_s: 1.0

pybullet_sim:
  ros__parameters:
    robot: coman
    gui: false
    mode: position                  # position (PyBullet motors) or kinematic
    time_step_s: 0.004166666666666667
    publish_period_s: 0.008         # /joint_states period [s]
    real_time: true
    max_steps_per_tick: 4
    position_gain: 0.5
    velocity_gain: 1.0
    max_force: 500.0
    gravity: true
    contact_check_period_s: 0.05
    publish_description: true
    diagnostics_period_s: 1.0

robot_driver:
  ros__parameters:
    robot: coman
    control_period_s: 0.008
    output_topic: /coman/joint_command
    output_type: joint_state        # joint_state, float64_multi_array or joint_trajectory
    state_topic: /coman/joint_states  # the robot's measured joint states (required: nothing is sent before them)
    open_loop: false                # true (with start_pose, no state_topic): simulation and bench tests only
    tracking_tolerance_rad: 0.3     # measured this far from the command (any joint) ...
    tracking_timeout_s: 0.5         # ... for this long, or no measured state for this long: stall (hold, ERROR)
    watchdog_s: 0.1
    ease_after_s: 2.0
    ease_velocity_scale: 0.2
    catch_up_velocity_scale: 0.5
    acceleration: 10.0
    velocity_scale: 0.85            # of the URDF velocity limits: 15% headroom for transport jitter to the robot
    max_step_periods: 1.0
    jitter_s: 0.001
    pace_max_s: 0.05
    trajectory_time_s: 0.0          # joint_trajectory: 0 = one control period
    check_collisions: true
    publish_description: true
    diagnostics_period_s: 1.0
