# A recorded run played back onto the bus in place of the robot (lcm-logplayer, the real
# one): lcm-spy (lcdr-spy), lcdr-launch --status, a recorder (--record) and lcdr-report see
# it as they see a live run. Schema: deploy/README.md.
#
#   build/bin/lcdr-launch deploy/replay.yaml --set LOG=build/demo/paper_circle/run.lcmlog
#   build/bin/lcdr-launch deploy/replay.yaml --set LOG=run.lcmlog --set SPEED=4 --record again.lcmlog
#   build/bin/lcdr-spy                       # in another terminal, same URL
#
# To try an estimator or controller change on a recording, use lcdr-replay instead: it runs
# the stages' library code on the log as fast as the CPU allows and compares the outputs.
description: a recorded run played back (lcm-logplayer) in place of the robot

lcm_url: "udpm://239.255.76.67:7667?ttl=0"

# LOG has no default: the launcher refuses to start without --set LOG=FILE.
defaults:
  SPEED: "1.0"              # playback speed multiplier

processes:
  - name: player
    # The launcher gives it the deployment's URL in LCM_DEFAULT_URL. It publishes the
    # recorded HEARTBEATs, not its own: it is not watched. Its end (the log played out)
    # ends the deployment.
    command: [lcm-logplayer, "--speed=${SPEED}", "${LOG}"]
    required: true
    heartbeat: false
