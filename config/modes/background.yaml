# The recorder and the lifecycle manager in the background: SCHED_BATCH at nice 10
# (realtime.background; no privilege needed), so their wake-ups wait for the plant and the
# control chain instead of preempting them.  For a real-time graph without the realtime option
# (whose SCHED_FIFO priorities already put the chain first); in lock-step it slows the loop,
# since the plant waits for the recorder.  Not the default: side by side on this project's
# 2-CPU machine its effect on latency was within the host's run-to-run spread (README, Timing;
# `make timing-background` measures it on yours).
# Use: `python -m throttle_bringup.run SCENARIO --no-lockstep --params-file
# config/modes/background.yaml`, or `ros2 launch throttle_bringup throttle_graph.launch.py
# params_file:=...`.
/**/recorder:
  ros__parameters:
    realtime:
      background: true
/**/lifecycle_manager:
  ros__parameters:
    realtime:
      background: true
