# pick_place_bullet: the paper's youBot find-pick-and-place task learned in physics
# (pybullet, headless). The seven EBs run as neural dynamics (dftseq.behavior) on a
# primitive-shape KUKA youBot; their CoS/CoD nodes are the learner's stable states. Failures
# are not drawn from a table: they happen in physics (an unmet precondition - the target was
# not found - or the 200-tick timer CoD when a behaviour cannot reach its goal). The final
# reward comes only when open gripper leaves the yellow block inside the container.
#
# Exploration is faster than in the paper's numerical runs (epsilon decay 0.999 per
# transition, alpha 0.3) so one trial learns in physics within minutes on 2 cores.
# Start from values learned on the calibrated abstract task to save most of that time:
#   dftseq calibrate tasks/pick_place_bullet.yaml --attempts 4 --out tasks/pick_place_calibrated.yaml
#   dftseq train tasks/pick_place_calibrated.yaml
#   dftseq train tasks/pick_place_bullet.yaml --set bullet.init_values=runs/<abstract run> \
#       --set exploration.epsilon0=0.2 --transitions 300
name: pick_place_bullet
description: youBot find-pick-and-place in pybullet; seven neural-dynamic EBs, T(lambda) with shaping.
world: bullet
agent: neural

behaviours:
  - visual_search
  - approach_target
  - orient_arm
  - reach
  - close_gripper
  - approach_deposit
  - open_gripper

sequence: [visual_search, approach_target, orient_arm, reach, close_gripper, approach_deposit,
           open_gripper]

failure:
  timeout: 200        # behaviour ticks (30 Hz) until the timer CoD fires

reward:
  final: 100
  shaping: {enabled: true, step: 1}

learner:
  kind: tlearn
  alpha: 0.3
  gamma: 0.5
  lambda: 0.95

exploration:
  epsilon0: 1.0
  decay: 0.999

run:
  trials: 1
  transitions: 3000
  seed: 0
  checkpoint_every: 25

bullet:
  target_colour: yellow
  randomise: true     # the layout is jittered at every reset from the trial's seed
