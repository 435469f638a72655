# Periodic evaluation (256 static goals, deterministic policy) of three from-scratch runs of the
# same command: without and with the asymmetric critic, and with the adaptive learning rate
# capped at 3e-4 (docs/learning.md, "An asymmetric critic"). From the repository root:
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
L = 'base priv lrmax3e-4'
T = 'paper-critic asymmetric-critic lr-max-3e-4'
f(i) = 'docs/training/asymmetric/'.word(L, i).'/eval_log.csv'
plot_it = "plot for [i=1:3] f(i) using 1:($5*100) with lines lw 2 lc i title word(T, i).' success', for [i=1:3] f(i) using 1:($7*100) axes x1y2 with lines dt 2 lc i title word(T, i).' median error'"
set terminal pngcairo size 1000,600
set output 'docs/training/asymmetric/learning_curves.png'
eval(plot_it)
set terminal svg size 1000,600
set output 'docs/training/asymmetric/learning_curves.svg'
eval(plot_it)
