#!/bin/bash
# issue 40's benchmark block: the machine idle (campaign stopped), one thread per run
cd /work/main
L=runs/bench/logs
date > $L/block.start; uptime >> $L/block.start
python -m studies.bench.per_gel --apart runs/bench/square-early.ckpt runs/bench/row-early.ckpt runs/bench/colony-early.ckpt \
  --touching runs/bench/pinwheel-p2.ckpt runs/bench/row-gathered.ckpt runs/bench/colony-gathered.ckpt \
  --dt 0.125 --span 10 --rounds 3 > $L/per_gel.txt 2>&1
python -m studies.bench.versus --old /work/old-111a333 \
  --checkpoint runs/bench/pinwheel-p2.ckpt:100 --checkpoint runs/bench/still-p2.ckpt:150 \
  --checkpoint runs/bench/colony-early.ckpt:20 --checkpoint runs/bench/colony-gathered.ckpt:20 \
  --checkpoint runs/bench/row-early.ckpt:40 \
  --dt 0.125 --rounds 3 > $L/versus-states.txt 2>&1
python -m studies.bench.versus --old /work/old-111a333 --scene four-square:200 --scene four-square-random-phase-n10:40 \
  --rounds 3 > $L/versus-scenes.txt 2>&1
python -m studies.bench.versus --old /work/old-111a333 --checkpoint runs/bench/pinwheel-p2.ckpt:100 \
  --checkpoint runs/bench/colony-gathered.ckpt:20 --dt 0.125 --rounds 1 --pair > $L/versus-pair.txt 2>&1
# the Newton tolerance: TOL_COEF 4e-6 (main) against 4e-5 and 4e-4 (worktrees)
for T in main exp-tol5 exp-tol4; do
  for S in pinwheel still; do
    (cd /work/$T && PYTHONPATH=/work/$T python -m studies.numerics.precision_checkpoint /work/main/runs/bench/$S-p2.ckpt \
      --dt 0.125 --span 200 --out /work/main/runs/i40/precision/$S-p2-tol-$T.npz \
      --reference /work/main/runs/i40/precision/$S-p2-ref.npz) >> $L/tolerance-precision.txt 2>&1
  done
done
for T in exp-tol5 exp-tol4; do
  python -m studies.bench.versus --old /work/main --new /work/$T --checkpoint runs/bench/pinwheel-p2.ckpt:100 \
    --checkpoint runs/bench/colony-gathered.ckpt:20 --dt 0.125 --rounds 3 \
    > $L/tolerance-versus-$T.txt 2>&1
done
date > $L/block.end; uptime >> $L/block.end
