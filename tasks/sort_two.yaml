# yaml-language-server: $schema=./dftseq-task.schema.json
# abstract twin of sort_two_bullet: 14 behaviours, single-block calibrated rates per block
# sort_two: the abstract twin of sort_two_bullet - the same 14 behaviours (the seven EBs bound
# to the yellow block, then to the red block) on the transition simulator; the rewarding
# sequence deposits the yellow block, then the red block.
#
# The failure rates and success durations are NOT a calibration of this scene: they are
# pick_place_bullet_calibrated.yaml's single-block rates (dftseq calibrate pick_place_bullet,
# 4 staged attempts per pair, seed 0), repeated for each block - block X's state rows hold
# block X's behaviours with the single-block rates; from the open-gripper state of one block
# the other block's behaviours start as from the start state (the failure row); the failure
# (start) state allows either block's search and open gripper. Behaviours not listed from a
# state fail (default 1.0). A calibration of the two-block scene itself is still to be made.
name: sort_two
description: Abstract sort-two (yellow then red into the container); single-block calibrated rates, repeated per block.
world: abstract
agent: transition

behaviours:
  - visual_search_yellow_block
  - approach_target_yellow_block
  - orient_arm_yellow_block
  - reach_yellow_block
  - close_gripper_yellow_block
  - approach_deposit_yellow_block
  - open_gripper_yellow_block
  - visual_search_red_block
  - approach_target_red_block
  - orient_arm_red_block
  - reach_red_block
  - close_gripper_red_block
  - approach_deposit_red_block
  - open_gripper_red_block

sequence: [visual_search_yellow_block, approach_target_yellow_block, orient_arm_yellow_block, reach_yellow_block,
           close_gripper_yellow_block, approach_deposit_yellow_block, open_gripper_yellow_block,
           visual_search_red_block, approach_target_red_block, orient_arm_red_block, reach_red_block,
           close_gripper_red_block, approach_deposit_red_block, open_gripper_red_block]

failure:
  default: 1.0
  timeout: 200
  from:
    visual_search_yellow_block: {visual_search_yellow_block: 0.000, approach_target_yellow_block: 0.000, orient_arm_yellow_block: 0.000, open_gripper_yellow_block: 0.000}
    approach_target_yellow_block: {visual_search_yellow_block: 0.000, approach_target_yellow_block: 0.000, orient_arm_yellow_block: 0.000, open_gripper_yellow_block: 0.000}
    orient_arm_yellow_block: {visual_search_yellow_block: 0.000, approach_target_yellow_block: 0.000, orient_arm_yellow_block: 0.000, reach_yellow_block: 0.000, open_gripper_yellow_block: 0.000}
    reach_yellow_block: {visual_search_yellow_block: 0.000, approach_target_yellow_block: 0.000, orient_arm_yellow_block: 0.000, reach_yellow_block: 0.000, close_gripper_yellow_block: 0.000, open_gripper_yellow_block: 0.000}
    close_gripper_yellow_block: {visual_search_yellow_block: 0.000, approach_target_yellow_block: 0.000, orient_arm_yellow_block: 0.000, reach_yellow_block: 0.000, close_gripper_yellow_block: 0.000, approach_deposit_yellow_block: 0.250, open_gripper_yellow_block: 0.000}
    approach_deposit_yellow_block: {visual_search_yellow_block: 0.250, approach_target_yellow_block: 0.250, close_gripper_yellow_block: 0.250, approach_deposit_yellow_block: 0.750, open_gripper_yellow_block: 0.000}
    open_gripper_yellow_block: {visual_search_yellow_block: 0.000, open_gripper_yellow_block: 0.000, visual_search_red_block: 0.000, open_gripper_red_block: 0.000}
    visual_search_red_block: {visual_search_red_block: 0.000, approach_target_red_block: 0.000, orient_arm_red_block: 0.000, open_gripper_red_block: 0.000}
    approach_target_red_block: {visual_search_red_block: 0.000, approach_target_red_block: 0.000, orient_arm_red_block: 0.000, open_gripper_red_block: 0.000}
    orient_arm_red_block: {visual_search_red_block: 0.000, approach_target_red_block: 0.000, orient_arm_red_block: 0.000, reach_red_block: 0.000, open_gripper_red_block: 0.000}
    reach_red_block: {visual_search_red_block: 0.000, approach_target_red_block: 0.000, orient_arm_red_block: 0.000, reach_red_block: 0.000, close_gripper_red_block: 0.000, open_gripper_red_block: 0.000}
    close_gripper_red_block: {visual_search_red_block: 0.000, approach_target_red_block: 0.000, orient_arm_red_block: 0.000, reach_red_block: 0.000, close_gripper_red_block: 0.000, approach_deposit_red_block: 0.250, open_gripper_red_block: 0.000}
    approach_deposit_red_block: {visual_search_red_block: 0.250, approach_target_red_block: 0.250, close_gripper_red_block: 0.250, approach_deposit_red_block: 0.750, open_gripper_red_block: 0.000}
    open_gripper_red_block: {visual_search_red_block: 0.000, open_gripper_red_block: 0.000, visual_search_yellow_block: 0.000, open_gripper_yellow_block: 0.000}
    failure: {visual_search_yellow_block: 0.000, open_gripper_yellow_block: 0.000, visual_search_red_block: 0.000, open_gripper_red_block: 0.000}

preconditions:
  approach_target_yellow_block: [visual_search_yellow_block, approach_target_yellow_block, orient_arm_yellow_block, reach_yellow_block, close_gripper_yellow_block, approach_deposit_yellow_block]
  orient_arm_yellow_block: [visual_search_yellow_block, approach_target_yellow_block, orient_arm_yellow_block, reach_yellow_block, close_gripper_yellow_block, approach_deposit_yellow_block]
  reach_yellow_block: [visual_search_yellow_block, approach_target_yellow_block, orient_arm_yellow_block, reach_yellow_block, close_gripper_yellow_block, approach_deposit_yellow_block]
  approach_target_red_block: [visual_search_red_block, approach_target_red_block, orient_arm_red_block, reach_red_block, close_gripper_red_block, approach_deposit_red_block]
  orient_arm_red_block: [visual_search_red_block, approach_target_red_block, orient_arm_red_block, reach_red_block, close_gripper_red_block, approach_deposit_red_block]
  reach_red_block: [visual_search_red_block, approach_target_red_block, orient_arm_red_block, reach_red_block, close_gripper_red_block, approach_deposit_red_block]

durations:
  visual_search_yellow_block: [15, 147]
  approach_target_yellow_block: [11, 74]
  orient_arm_yellow_block: [12, 59]
  reach_yellow_block: [13, 67]
  close_gripper_yellow_block: [11, 19]
  approach_deposit_yellow_block: [24, 199]
  open_gripper_yellow_block: [16, 27]
  visual_search_red_block: [15, 147]
  approach_target_red_block: [11, 74]
  orient_arm_red_block: [12, 59]
  reach_red_block: [13, 67]
  close_gripper_red_block: [11, 19]
  approach_deposit_red_block: [24, 199]
  open_gripper_red_block: [16, 27]

reward:
  final: 100.0
  shaping: {enabled: true, step: 1.0}

learner:
  kind: tlearn
  alpha: 0.3
  gamma: 0.2
  lambda: 0.95

# Exploration is slower than the single-block task's (decay 0.999 there): with 0.999, 0 of 4
# trials (seed 0) found the 14-step sequence within 20,000 transitions (epsilon is ~0 by
# ~5,000). With 0.9999, within 100,000 transitions (measured 2026-12-20, 8 trials per root
# seed): seed 0 7/8, seed 1 4/8, seed 2 2/8 learned a fully correct policy (13/24 = 54 %,
# Wilson 95 % 35-72 %; the others are right-censored at 100,000), first correct sequence at a
# median of 30,159 / 23,657 / 25,814 transitions among those that learned.
exploration:
  epsilon0: 1.0
  decay: 0.9999

run:
  trials: 20
  transitions: 100000
  seed: 0
  checkpoint_every: 500
