# yaml-language-server: $schema=./dftseq-task.schema.json
# the youBot in pybullet sorts two blocks: yellow, then red, into the container; 14 bound EBs
# sort_two_bullet: the yellow block, then the red block, into the green container - the paper's
# "bring coloured objects to the grey box" with two objects, learned in physics (pybullet).
# The seven EBs are bound to each block (docs/bullet.md, "Behaviours bound to objects"): 14
# EBs, each with its own intention, CoS and CoD nodes and its own stable state for the
# learner; the active EB's block biases the perceptual field (the colour ridge). Bound EBs are
# named <kind>_<target>, e.g. approach_target_red_block. Approach target, orient arm and reach
# need the visual search of their own block (its CoS memory, reset by any failure).
# Shaping pays every correct step of the 14; depositing the yellow block is such a step (the
# episode goes on); the final reward comes when the red block is in with the yellow block
# still in (bullet.deliver, in order). A block in the container out of that order ends the
# episode unrewarded. Its abstract twin is sort_two.yaml.
name: sort_two_bullet
description: youBot sorts two blocks in pybullet (yellow, then red, into the container); 14 bound neural-dynamic EBs, T(lambda) with shaping.
world: bullet
agent: neural

behaviours:
  - visual_search: {target: yellow_block}
  - approach_target: {target: yellow_block}
  - orient_arm: {target: yellow_block}
  - reach: {target: yellow_block}
  - close_gripper: {target: yellow_block}
  - approach_deposit: {target: yellow_block, container: container}
  - open_gripper: {target: yellow_block, container: container}
  - visual_search: {target: red_block}
  - approach_target: {target: red_block}
  - orient_arm: {target: red_block}
  - reach: {target: red_block}
  - close_gripper: {target: red_block}
  - approach_deposit: {target: red_block, container: container}
  - open_gripper: {target: red_block, container: container}

sequence: [visual_search_yellow_block, approach_target_yellow_block, orient_arm_yellow_block,
           reach_yellow_block, close_gripper_yellow_block, approach_deposit_yellow_block,
           open_gripper_yellow_block,
           visual_search_red_block, approach_target_red_block, orient_arm_red_block,
           reach_red_block, close_gripper_red_block, approach_deposit_red_block,
           open_gripper_red_block]

failure:
  timeout: 200        # behaviour ticks (30 Hz) until the timer CoD fires

reward:
  final: 100
  shaping: {enabled: true, step: 1}

learner:             # pick_place_bullet's physics settings
  kind: tlearn
  alpha: 0.3
  gamma: 0.2
  lambda: 0.95

exploration:         # epsilon per state, 0.99 per visit, floor 0.05: the long-sequence
  epsilon0: 1.0      # remedy (docs/reproduction/beyond.md section 4); the abstract twin
  per_state: true    # tasks/sort_two.yaml learns with it in 100 of 100 trials (KM median
  decay: 0.99        # 8,325 transitions), 66 of 100 within this file's 9,000
  epsilon_min: 0.05

run:
  trials: 1
  transitions: 9000
  seed: 0
  checkpoint_every: 25

bullet:
  randomise: true     # the layout is jittered at every reset from the trial's seed
  scene:             # compact: from the container the other block is ~1.5 m away (at 80 px
    blocks:          # a 4 cm block is then ~1.5 px wide; from 2.8 m it flickers below a pixel)
      yellow_block: {colour: yellow, position: [1.0, 0.2]}
      red_block: {colour: red, position: [-1.0, 0.2]}   # the two swap sites at random resets
      blue_block: {colour: blue, region: {x: [-0.3, 0.3], y: [1.1, 1.3]}}  # a distractor
    containers:
      container: {colour: green, position: [0.0, -0.9]}
    obstacles:
      - {position: [-1.3, -1.0]}
      - {position: [1.3, -1.0]}
  deliver:
    - {block: yellow_block, into: container}
    - {block: red_block, into: container}
