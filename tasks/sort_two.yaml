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

# Exploration: epsilon per state, decaying 0.99 with each visit of that state down to a
# floor of 0.05 (the long-sequence configuration of docs/reproduction/beyond.md section 4,
# faster, with a floor that keeps the frontier explored). Measured 2026-12-21, 100 trials x
# 100,000 transitions, checkpoints every 25: root seed 0 100/100 learned (Wilson 95 %
# [96, 100]), first correct policy KM median 8,325 [8,125, 8,725] transitions; seed 1
# 100/100, 8,225 [7,575, 8,575]. Within 9,000 transitions (the physics file's budget):
# 66/100 [56, 75] and 71/100 [61, 79]. Without the floor 89/100 [81, 94] (seed 0, the
# rest never correct: epsilon ran out first); decay 0.998 without a floor learns in 100/100
# too, but with a KM median of 30,191 [29,464, 30,559]; one global epsilon decaying 0.9999
# per transition in 36/100.
exploration:
  epsilon0: 1.0
  per_state: true
  decay: 0.99
  epsilon_min: 0.05

run:
  trials: 20
  transitions: 100000
  seed: 0
  checkpoint_every: 500
