#!/bin/bash
# the quiet re-measure: the states apart, the scenes, two at once
cd /work/main
L=runs/bench/logs2; mkdir -p $L
date > $L/block.start; uptime >> $L/block.start
python -m studies.bench.versus --old /work/old-111a333 \
  --checkpoint runs/bench/row-early.ckpt:40 --checkpoint runs/bench/colony-early.ckpt:20 \
  --dt 0.125 --rounds 3 > $L/versus-apart.txt 2>&1
python -m studies.bench.versus --old /work/old-111a333 --checkpoint runs/bench/pinwheel-p2.ckpt:100 \
  --checkpoint runs/bench/colony-gathered.ckpt:20 --dt 0.125 --rounds 1 --pair > $L/versus-pair.txt 2>&1
date > $L/block.end; uptime >> $L/block.end
