# The trainer's learning check (docs/benchmarks.md, section train): does training teach the
# model something that carries over to sessions it never saw? The quickstart's simulated
# world and sessions (run scripts/quickstart.sh first, or `lidarpr simulate` and
# `lidarpr cache build` with configs/quickstart.yaml), paired across lanes:
#   training    00 (forward, right lane) + 02 (reverse, the other lane 3.5 m away, changes,
#               moving objects), one world frame: every positive across the two is a
#               3.5 m lateral shift and a reversal;
#   validation  04 (a line 1.5 m from 00's, heavier changes, moving objects);
#   evaluation  held out, the same kind of pair: queries 01 (forward, other lane, changes)
#               against database 03 (reverse, 00's line, changes), inter-sequence.
# The untrained model barely recognises places across lanes (range R@1 0.09), so a rise
# measures learning; the quickstart's own pairs (a drive and its reverse on one line) start
# near 0.8 for range and leave little to learn.
#   bash scripts/learning_check.sh configs/learning_check.yaml range 01 03 00
# Against the quickstart (whose pairs, head, negatives and LoRA lr it shares: the mean+std
# head, semi-hard negatives, LoRA lr 1e-3): the random-init backbone instead of the
# pretrained stand-in, and 50 epochs, the paper's, instead of 6.
base: quickstart.yaml
experiment: learning_check
model:
  # The random-init backbone (step 1 of scripts/quickstart.sh), not the pretrained
  # stand-in: this checks that training alone teaches something.
  backbone: ${LIDARPR_QUICKSTART:-data/quickstart}/dinov3_tiny.pt
  head: {type: mean_std}
train:
  epochs: 50
  data: {sequences: ["00", "02"]}
  validation: {sequence: "04"}
  mining: {negative: semi_hard}
  optimizer:
    lora: {lr: 1.0e-3}
