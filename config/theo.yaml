# lwl2_ros node parameters for theo, in the ROS 2 params layout. GENERATED from the nodes' parameter
# tables by `python -m lwl2_ros.nodes.param_files`: change a default in its node, a deployment choice in
# lwl2_ros/nodes/param_files.py, then regenerate (a test checks the files agree with the tables).
#   ros2 run lwl2_ros <node> --ros-args --params-file config/theo.yaml
# Types and bounds: `ros2 param describe <node> <name>`; a bad value is refused at start-up, with why.
# Safety parameters are read-only at run time: change them here and restart the node.

mocap_player:
  ros__parameters:
    # skeleton bag (folder/.mcap/.db3), BVH or DeepMimic file, or DeepMimic clip name (read-only)
    source: "humanoid3d_punch"
    # PoseArray topic to replay from a bag (read-only)
    bag_topic: "/mocap/skeleton"
    # output topic (geometry_msgs/PoseArray) (read-only)
    topic: "mocap/skeleton"
    # playback speed factor (2.0 = twice as fast)
    rate: 1.0
    # start again at the end
    loop: true
    # stop after this many passes (0 = no limit)
    max_loops: 0
    # bags: write the publish time into the header stamps (clips are always stamped with the publish time)
    restamp: true
    # publish the frame stamps on /clock (for use_sim_time)
    publish_clock: false
    # clips: joints to publish, in this order (keypoint names map through the clip's keypoints) (read-only)
    skeleton.joints: ["hips", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand"]
    # clips: append the hip joints r_hip, l_hip when the clip has them (read-only)
    include_hips: true
    # header frame_id of clip frames
    frame_id: "world"
    # wait this long before the first frame [s]
    start_delay_s: 0.0
    # wait until this many subscribers are matched (0 = do not wait)
    wait_for_subscribers: 0
    # wait until a recorder reports on /lwl2/recorder/status that its own subscriptions matched these topics ([] =
    # do not wait) (read-only)
    # wait_for_recorder: []  (the default; an empty list cannot be typed here)
    # give up waiting for subscribers (and the recorder) after this long [s]
    wait_timeout_s: 10.0
    # after the subscribers matched, wait this long before the first frame: discovery is two-sided, and a
    # subscriber that has not yet matched the player on its side misses the first frames [s]
    match_settle_s: 1.0
    # period of the status on /diagnostics [s]
    diagnostics_period_s: 1.0

retargeter:
  ros__parameters:
    # robot name (a folder in models/) or path to a robot folder (read-only)
    robot: "theo"  # deployment choice; the node's default: "theo"
    # retargeting method (read-only)
    method: "lwl2"
    # trained model folder ('' = models/<robot>/lwl2) (read-only)
    model_dir: ""
    # use the ik method when the lwl2 model folder does not exist (never when a model file fails its integrity
    # check: that stops the node) (read-only)
    fallback_to_ik: false
    # K: largest number of blended neighbours tried (read-only)
    k_max: 3
    # neighbour weights (read-only)
    kernel: "inverse_distance"
    # approximate k-NN: neighbours at most (1 + eps) times farther than the exact ones (0 = exact) (read-only)
    knn_eps: 1.0
    # average: the paper's weighted averages (k = K..1); linear: first a locally weighted linear fit over k_fit
    # neighbours, then the averages (read-only)
    fit: "linear"
    # neighbours of the linear fit (read-only)
    k_fit: 24
    # slope regularisation of the linear fit (read-only)
    ridge: 0.1
    # most Gauss-Newton steps of the LWL² pose towards the frame's joint-of-interest targets (fewer once a step no
    # longer helps), kept when feasible (0 = the look-up alone) (read-only)
    refine_iterations: 2
    # weight pulling the refinement back to the LWL² pose (read-only)
    refine_posture: 0.03
    # the refined target stays within refine_box x velocity limits x the time since the last target's frame of it
    # (0 = no bound) (read-only)
    refine_box: 0.8
    # joint names of the PoseArray, in order ([] = from mocap/skeleton_info)
    # skeleton.joints: []  (the default; an empty list cannot be typed here)
    # joint names of the keypoints ['hips', 'r_shoulder', 'r_elbow', 'r_hand', 'l_shoulder', 'l_elbow', 'l_hand']
    # ([] = from the info, or the keypoint names themselves)
    # skeleton.keypoints: []  (the default; an empty list cannot be typed here)
    # right and left hip joints (the facing direction, used when present)
    skeleton.hip_joints: ["r_hip", "l_hip"]
    # a stamp this much older than the last starts a new stream (0 = never); a stamp interval above it is odd
    # (stamps never order or drop frames) (read-only)
    stamp_reset_s: 1.0
    # a stamp this far ahead of this node's clock is counted as odd [s] (read-only)
    future_stamp_s: 0.5
    # header frame_ids a skeleton may have (z up) (read-only)
    allowed_frame_ids: ["world", "map", "mocap", "odom"]
    # [low, high] of a plausible human's upper arm m (read-only)
    plausibility.upper_arm_m: [0.15, 0.5]
    # [low, high] of a plausible human's forearm m (read-only)
    plausibility.forearm_m: [0.12, 0.45]
    # [low, high] of a plausible human's shoulder width m (read-only)
    plausibility.shoulder_width_m: [0.12, 0.6]
    # [low, high] of a plausible human's hip neck m (read-only)
    plausibility.hip_neck_m: [0.2, 0.8]
    # [low, high] of a plausible human's hip width m (read-only)
    plausibility.hip_width_m: [0.05, 0.5]
    # [low, high] of a plausible human's body scale m (read-only)
    plausibility.body_scale_m: [0.8, 3.0]
    # plausible human: left right ratio (read-only)
    plausibility.left_right_ratio: 1.5
    # plausible human: max distance m (read-only)
    plausibility.max_distance_m: 20.0
    # period of the status on /diagnostics [s]
    diagnostics_period_s: 1.0

transition_planner:
  ros__parameters:
    # robot name (a folder in models/) or path to a robot folder (read-only)
    robot: "theo"  # deployment choice; the node's default: "theo"
    # control period [s]; 0 = the robot's control period (robot.yaml) (read-only)
    control_period_s: 0.0
    # fraction of the URDF velocity limits the commands may use (read-only)
    velocity_scale: 0.85  # deployment choice; the node's default: 1.0
    # acceleration limit of every joint [rad/s²] (read-only)
    acceleration: 40.0
    # control steps of the straight line checked ahead of the robot, checked again before it gets there (0 = the
    # whole line at once) (read-only)
    lookahead_steps: 4
    # trained model folder ('' = models/<robot>/lwl2), where the pose graph is looked for (read-only)
    model_dir: ""
    # pose graph file ('' = <model_dir>/pose_graph.npz when present, 'none' = straight lines only) (read-only)
    pose_graph: ""
    # /joint_states this far outside the joint limits are clipped into them for the start (further out: refused)
    # (read-only)
    start_tolerance_rad: 0.02
    # a target stamp this far ahead of the node's clock is counted as odd (`stamp` on /diagnostics; targets are
    # planned by arrival whatever their stamps) [s] (0 = never) (read-only)
    future_stamp_s: 0.5
    # re-plan from the collision guard's command when it holds one (listens to /lwl2/guard_hold) (read-only)
    follow_guard: true
    # after re-planning from a held command, repeats of it within this time are taken for refusals of commands
    # still in flight [s] (read-only)
    resync_window_s: 0.05
    # listen to /joint_states until the commands have gone out this long without the guard refusing them for want
    # of a pose (again after such a refusal); 0 = always (each state message costs a callback; the tracking error
    # on /diagnostics needs them) (read-only)
    states_window_s: 1.0
    # leave a periodic command out when the next target is due within this long (its command follows at once):
    # targets at 105–125 Hz then give one command each, not two 0.3 ms apart at 120 Hz; 0 = never [s] (read-only)
    merge_window_s: 0.0015
    # no target for this long: hold (brake within the acceleration limit, then zero-velocity commands) [s] (read-
    # only)
    dropout_s: 0.1
    # held for a dropout this long: ease to safe_pose [s] (read-only)
    ease_after_s: 2.0
    # fraction of the velocity limits for easing to safe_pose (read-only)
    ease_velocity_scale: 0.2
    # pose eased to after a dropout ([] = the robot's neutral pose); must be safe (read-only)
    # safe_pose: []  (the default; an empty list cannot be typed here)
    # period of the status on /diagnostics [s]
    diagnostics_period_s: 1.0

collision_guard:
  ros__parameters:
    # robot name (a folder in models/) or path to a robot folder (read-only)
    robot: "theo"  # deployment choice; the node's default: "theo"
    # control period [s]; 0 = the robot's control period (robot.yaml) (read-only)
    control_period_s: 0.0
    # fraction of the URDF velocity limits a command may use (read-only)
    velocity_scale: 0.85  # deployment choice; the node's default: 1.0
    # the velocity gate's one timing slack: any two forwarded commands D s apart differ by at most the velocity
    # limits × (D + jitter_s); a command that comes earlier waits for its turn [s] (read-only)
    jitter_s: 0.001
    # a step from the last forwarded command covers at most this many periods at the velocity limits (also after a
    # pause) (read-only)
    max_step_periods: 1.0
    # a safe command that only comes early (arrival jitter, a burst held up on the way) waits for its turn, in
    # order with the ones after it, at most this long [s] (0 = refuse it and hold) (read-only)
    pace_max_s: 0.05
    # forward nothing before /joint_states arrived (the first command is checked against them) (read-only)
    require_joint_states: true
    # the first command may differ from /joint_states by one step plus this (read-only)
    start_tolerance_rad: 0.05
    # hold on a refusal: a fresh JointState of the held pose, zero velocity (at most one per control period)
    # (read-only)
    republish_on_reject: true
    # publish /lwl2/capsules at most this often (0 = never)
    markers_period_s: 0.1
    # frame_id of the capsule markers ('' = the robot's base link)
    markers_frame: ""
    # keep listening to /joint_states after the first forwarded command (they are only needed to check it; each
    # state message costs a callback) (read-only)
    keep_states: false
    # period of the status on /diagnostics [s]
    diagnostics_period_s: 1.0

pybullet_sim:
  ros__parameters:
    # robot name (a folder in models/) or path to a robot folder (read-only)
    robot: "theo"  # deployment choice; the node's default: "theo"
    # open the PyBullet GUI (DIRECT otherwise) (read-only)
    gui: false
    # position: PyBullet position motors; kinematic: joints set to each command (read-only)
    mode: "position"
    # physics time step [s] (read-only)
    time_step_s: 0.004166666666666667
    # period of /joint_states [s] (the physics is stepped then) (read-only)
    publish_period_s: 0.008
    # step the physics to keep up with the wall clock (else a fixed number of steps per publish period) (read-
    # only)
    real_time: true
    # real_time: at most this many physics steps per publish period (a sim that falls behind drops the rest of its
    # backlog instead of starving the executor; counted as dropped_physics_steps on /diagnostics)
    max_steps_per_tick: 4
    # PyBullet position motor gain (kp)
    position_gain: 0.5
    # PyBullet position motor velocity gain (kd)
    velocity_gain: 1.0
    # largest motor force/torque [N m]
    max_force: 500.0
    # simulate gravity (read-only)
    gravity: true
    # start pose of the controlled joints ([] = zero pose) (read-only)
    # initial_pose: []  (the default; an empty list cannot be typed here)
    # count self-contacts this often (0 = never)
    contact_check_period_s: 0.05
    # publish the URDF on /robot_description (latched) (read-only)
    publish_description: true
    # period of the status on /diagnostics [s]
    diagnostics_period_s: 1.0

robot_driver:
  ros__parameters:
    # robot name (a folder in models/) or path to a robot folder (read-only)
    robot: "theo"  # deployment choice; the node's default: "theo"
    # control period [s]; 0 = the robot's control period (robot.yaml) (read-only)
    control_period_s: 0.0
    # the robot's command topic (read-only)
    output_topic: "/theo/joint_command"  # deployment choice; the node's default: "/robot/joint_command"
    # message type of the output (read-only)
    output_type: "joint_state"
    # joint names of the output, one per controlled joint in the robot's order ([] = the robot's names) (read-
    # only)
    # output_joints: []  (the default; an empty list cannot be typed here)
    # the robot's measured joint states (sensor_msgs/JointState, named as the output); required unless open_loop
    # ('/joint_states' = the hardware publishes there itself, any other topic is relayed to /joint_states with the
    # robot's names) (read-only)
    state_topic: "/theo/joint_states"  # deployment choice; the node's default: ""
    # no measured states: the robot is assumed to stand at start_pose and the output is published as /joint_states
    # (simulation and bench tests only; logged as an ERROR) (read-only)
    open_loop: false
    # open loop only (required there): the pose the robot is assumed to stand in at start-up (read-only)
    # start_pose: []  (the default; an empty list cannot be typed here)
    # a measured pose farther than this from the last output (any joint) for longer than tracking_timeout_s is a
    # stall: the e-stop latches (read-only)
    tracking_tolerance_rad: 0.3
    # how long the measured pose may stay beyond tracking_tolerance_rad (or the measured states stay away) before
    # the driver latches the e-stop as a stall [s] (read-only)
    tracking_timeout_s: 0.5
    # hold the last output when no valid command came for this long [s] (read-only)
    watchdog_s: 0.1
    # after holding this long, ease to safe_pose [s] (read-only)
    ease_after_s: 2.0
    # pose eased to after silence ([] = zero pose) (read-only)
    # safe_pose: []  (the default; an empty list cannot be typed here)
    # fraction of the velocity limits for easing to the safe pose (read-only)
    ease_velocity_scale: 0.2
    # fraction of the velocity limits for ramping to a command too far from the last output (read-only)
    catch_up_velocity_scale: 0.5
    # acceleration limit for easing and catching up [rad/s²] (read-only)
    acceleration: 10.0
    # fraction of the URDF velocity limits a relayed command may use (read-only)
    velocity_scale: 0.85  # deployment choice; the node's default: 1.0
    # a step from the last output covers at most this many periods at the velocity limits (also after a pause)
    # (read-only)
    max_step_periods: 1.0
    # the velocity gate's one timing slack: any two outputs D s apart differ by at most the velocity limits × (D +
    # jitter_s); a command that comes earlier waits for its turn [s] (read-only)
    jitter_s: 0.001
    # a command that only comes early waits for its turn at most this long, else it is ramped to [s] (read-only)
    pace_max_s: 0.05
    # joint_trajectory: time_from_start of the point (0 = one period) (read-only)
    trajectory_time_s: 0.0
    # check capsules and exact geometry of every output (limits always) (read-only)
    check_collisions: true
    # publish the URDF on /robot_description (latched) (read-only)
    publish_description: true
    # period of the status on /diagnostics [s]
    diagnostics_period_s: 1.0
