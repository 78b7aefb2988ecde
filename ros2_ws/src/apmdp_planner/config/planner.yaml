# Defaults of the planner and sim_base nodes (apmdp_planner).
planner:
  ros__parameters:
    # Start waypoint until a /robot_pose arrives; "" = the map's first waypoint.
    start_waypoint: ""
    # Diagnose refusals (which conjuncts or landmarks make a task infeasible).
    explain_infeasible: true
sim_base:
  ros__parameters:
    speed_mps: 20.0
    # "" = the map's first waypoint.
    start_waypoint: ""
    publish_rate_hz: 20.0
