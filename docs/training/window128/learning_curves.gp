# Periodic evaluation (256 static goals, deterministic policy) of from-scratch runs of the
# heading-frame command with GAE lambda 1 and a 128-step rollout window (--envs 128 --horizon 128
# --minibatch 4096), with and without the action-std cap --sigma-max 1.5, against the shipped
# 32-step runs (docs/learning.md, "A 128-step rollout window"). From the repository root:
#   gnuplot docs/training/window128/learning_curves.gp
set datafile separator ','
set key below maxrows 6
set grid
set xlabel 'iteration'
set ylabel 'success rate [%] (deterministic, 256 episodes)'
set yrange [0:100]
set xrange [0:2500]
L = 'lambda1/tde lambda1/pid lambda1/indi gae/lambda1_seed2 gae/lambda1_seed3 window128/nocap_tde_seed1 window128/nocap_pid_seed1 gae/lambda1_seed2_h128 window128/tde_seed1 window128/tde_seed2 window128/tde_seed3 window128/pid_seed1 window128/pid_seed2 window128/pid_seed3 window128/indi_seed1 window128/indi_seed2 window128/indi_seed3'
T = '32-step-tde-seed-1 32-step-pid-seed-1 32-step-indi-seed-1 32-step-tde-seed-2 32-step-tde-seed-3 128-step-tde-seed-1 128-step-pid-seed-1 128-step-tde-seed-2 128+cap-tde-seed-1 128+cap-tde-seed-2 128+cap-tde-seed-3 128+cap-pid-seed-1 128+cap-pid-seed-2 128+cap-pid-seed-3 128+cap-indi-seed-1 128+cap-indi-seed-2 128+cap-indi-seed-3'
D = '2 2 2 2 2 3 3 3 1 1 1 1 1 1 1 1 1'
# colours: tde purple/red/orange, pid greens, indi blues (seed 1 / 2 / 3)
C = '#9400d3 #006400 #1e90ff #e41a1c #ff8c00 #9400d3 #006400 #e41a1c #9400d3 #e41a1c #ff8c00 #006400 #32cd32 #8fbc8f #1e90ff #00008b #87ceeb'
N = words(L)
f(i) = 'docs/training/'.word(L, i).'/eval_log.csv'
plot_it = "plot for [i=1:N] f(i) using 1:($5*100) with lines lw 2 dt int(word(D, i)) lc rgb word(C, i) title word(T, i)"
set terminal pngcairo size 1100,650
set output 'docs/training/window128/learning_curves.png'
eval(plot_it)
set terminal svg size 1100,650
set output 'docs/training/window128/learning_curves.svg'
eval(plot_it)
