# Periodic evaluation (256 static goals, deterministic policy) of the capped 128-step-window
# command run to 3500 iterations over the two forms of the estimator, seeds 1-3 (docs/learning.md,
# "The paper's estimator as written, trained over its own loop"), against iterations (the
# tde-literal runs shared the machine with other work, so their wall times are not comparable).
# From the repository root:
#   gnuplot docs/training/window128/eq3500/learning_curves_literal.gp
set datafile separator ','
set key below maxrows 2
set grid
set xlabel 'PPO iteration'
set ylabel 'success rate [%] (deterministic, 256 episodes)'
set yrange [0:100]
set xrange [0:3500]
L = 'tde_seed1 tde_seed2 tde_seed3 tde-literal_seed1 tde-literal_seed2 tde-literal_seed3'
T = 'tde-seed-1 tde-seed-2 tde-seed-3 tde-literal-seed-1 tde-literal-seed-2 tde-literal-seed-3'
# colours: the default form purple/red/orange, the paper's form greys (seed 1 / 2 / 3)
C = '#9400d3 #e41a1c #ff8c00 #000000 #555555 #999999'
N = words(L)
f(i) = 'docs/training/window128/eq3500/'.word(L, i).'/eval_log.csv'
plot_it = "plot for [i=1:N] f(i) using 1:($5*100) with lines lw 2 lc rgb word(C, i) title word(T, i)"
set terminal pngcairo size 1100,650
set output 'docs/training/window128/eq3500/learning_curves_literal.png'
eval(plot_it)
set terminal svg size 1100,650
set output 'docs/training/window128/eq3500/learning_curves_literal.svg'
eval(plot_it)
