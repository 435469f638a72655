# Periodic evaluation (256 static goals, deterministic policy) of the capped 128-step-window
# command run to 3500 iterations for every loop and seed, two runs side by side on one core each
# (docs/learning.md, "3500 iterations for every loop and seed"), against wall time. From the
# repository root:
#   gnuplot docs/training/window128/eq3500/learning_curves.gp
set datafile separator ','
set key below maxrows 3
set grid
set xlabel 'wall time [min] (one core, beside another run)'
set ylabel 'success rate [%] (deterministic, 256 episodes)'
set yrange [0:100]
set xrange [0:*]
L = 'tde_seed1 tde_seed2 tde_seed3 pid_seed1 pid_seed2 pid_seed3 indi_seed1 indi_seed2 indi_seed3'
T = 'tde-seed-1 tde-seed-2 tde-seed-3 pid-seed-1 pid-seed-2 pid-seed-3 indi-seed-1 indi-seed-2 indi-seed-3'
# colours: tde purple/red/orange, pid greens, indi blues (seed 1 / 2 / 3)
C = '#9400d3 #e41a1c #ff8c00 #006400 #32cd32 #8fbc8f #1e90ff #00008b #87ceeb'
N = words(L)
f(i) = 'docs/training/window128/eq3500/'.word(L, i).'/eval_log.csv'
plot_it = "plot for [i=1:N] f(i) using ($2/60):($5*100) with lines lw 2 lc rgb word(C, i) title word(T, i)"
set terminal pngcairo size 1100,650
set output 'docs/training/window128/eq3500/learning_curves.png'
eval(plot_it)
set terminal svg size 1100,650
set output 'docs/training/window128/eq3500/learning_curves.svg'
eval(plot_it)
