# The Lang2LTL-2 node graph: one entry per process, in start order. Read by the project's
# launcher (`make up`, tools/launch_graph.py) and by launch/lang2ltl2.launch.py (full ROS
# installs), so both start the same graph. Parameters here override each node's defaults.
nodes:
  - {package: semantic_map, executable: map_server_node, name: map_server}
  - {package: lang2ltl2_grounding, executable: srer_node, name: srer}
  - {package: lang2ltl2_grounding, executable: lt_node, name: lt}
  - {package: lang2ltl2_grounding, executable: reg_node, name: reg}
  - {package: lang2ltl2_grounding, executable: spg_node, name: spg}
  - {package: lang2ltl2_grounding, executable: grounding_node, name: grounding}
  - {package: apmdp_planner, executable: planner_node, name: planner}
  - {package: apmdp_planner, executable: sim_base_node, name: sim_base}
