# yaml-language-server: $schema=../../tasks/dftseq-task.schema.json
# The task written step by step in docs/bullet.md ("Writing your own task"): the red block
# into the green bin, then the yellow block into the cyan bin.
name: sort_two_bins_bullet
description: youBot puts the red block into the green bin, then the yellow block into the cyan bin.
world: bullet
agent: neural

behaviours:
  - visual_search: {target: red_block}
  - approach_target: {target: red_block}
  - orient_arm: {target: red_block}
  - reach: {target: red_block}
  - close_gripper: {target: red_block}
  - approach_deposit: {target: red_block, container: green_bin}
  - open_gripper: {target: red_block, container: green_bin}
  - visual_search: {target: yellow_block}
  - approach_target: {target: yellow_block}
  - orient_arm: {target: yellow_block}
  - reach: {target: yellow_block}
  - close_gripper: {target: yellow_block}
  - approach_deposit: {target: yellow_block, container: cyan_bin}
  - open_gripper: {target: yellow_block, container: cyan_bin}

sequence: [visual_search_red_block, approach_target_red_block, orient_arm_red_block,
           reach_red_block, close_gripper_red_block, approach_deposit_red_block,
           open_gripper_red_block,
           visual_search_yellow_block, approach_target_yellow_block, orient_arm_yellow_block,
           reach_yellow_block, close_gripper_yellow_block, approach_deposit_yellow_block,
           open_gripper_yellow_block]

failure:
  timeout: 200

reward:
  final: 100
  shaping: {enabled: true, step: 1}

learner: {kind: tlearn, alpha: 0.3, gamma: 0.2, lambda: 0.95}
exploration: {epsilon0: 1.0, decay: 0.999}
run: {trials: 1, transitions: 6000, seed: 0, checkpoint_every: 25}

bullet:
  scene:
    blocks:
      red_block: {colour: red, position: [1.0, 0.2]}
      yellow_block: {colour: yellow, position: [-1.0, 0.2]}
    containers:
      green_bin: {colour: green, position: [0.6, -1.1]}
      cyan_bin: {colour: cyan, position: [-0.6, -1.1]}
    obstacles: []
    shuffle: false
  deliver:
    - {block: red_block, into: green_bin}
    - {block: yellow_block, into: cyan_bin}
