# Periodic evaluation (256 static goals, deterministic policy) of from-scratch runs of the same
# command: the reference, the asymmetric critic, the observation statistics frozen after 500
# iterations, the adaptive learning rate capped at 1e-3 and 3e-4 (docs/learning.md, "An
# asymmetric critic"). From the repository root:
#   gnuplot docs/training/asymmetric/learning_curves.gp
set datafile separator ','
set key below
set grid
set xlabel 'iteration'
set ylabel 'success rate [%] (deterministic, 256 episodes)'
set y2label 'median position error [cm]'
set y2tics
set ytics nomirror
set yrange [0:100]
set y2range [0:50]
set xrange [0:1800]
L = 'base priv freeze500 lrmax1e-3 lrmax3e-4'
T = 'reference asymmetric-critic frozen-obs-stats lr-max-1e-3 lr-max-3e-4'
f(i) = 'docs/training/asymmetric/'.word(L, i).'/eval_log.csv'
plot_it = "plot for [i=1:5] f(i) using 1:($5*100) with lines lw 2 lc i title word(T, i).' success', for [i=1:5] f(i) using 1:($7*100) axes x1y2 with lines dt 2 lc i title word(T, i).' median error'"
set terminal pngcairo size 1000,600
set output 'docs/training/asymmetric/learning_curves.png'
eval(plot_it)
set terminal svg size 1000,600
set output 'docs/training/asymmetric/learning_curves.svg'
eval(plot_it)
