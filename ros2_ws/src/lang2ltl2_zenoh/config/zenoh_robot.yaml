# The zenoh_bridge of a robot graph (map_server, planner, sim_base) whose grounding runs in
# another graph: nl_command and ground_command are grounded through that graph's queryable
# (lang2ltl2/<grounding_namespace>/ground_command); commands may also arrive on
# lang2ltl2/<robot namespace>/nl_command. Set connect (the grounding graph's listen endpoint).
/**/zenoh_bridge:
  ros__parameters:
    serve_ground_command: false
    ground_over_zenoh: true
    grounding_namespace: ""
    export_topics: grounded_ltl,plan,task_status
    import_topics: nl_command
