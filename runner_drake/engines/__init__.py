"""The physics engines a scenario can run on (``simulation.engine``).

Drake's block diagram (runner_drake.systems) is the reference; this package
holds the other engine's shell, MuJoCo (:mod:`.mujoco_model`: the robot
built from ``models/runner.urdf``; :mod:`.mujoco_sim`: the closed loop with
the same fused controller). MuJoCo is an optional dependency (``pip install
-e ".[mujoco]"``): nothing here imports it until a MuJoCo run is asked for.
"""
