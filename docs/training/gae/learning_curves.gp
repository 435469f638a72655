# Periodic evaluation (256 static goals, deterministic policy) of from-scratch runs of the
# heading-frame command with the tde loop: the reference (lambda 0.95), the learning-rate cap
# lowered to 1e-4, the nominal plant, and lambda 1 over three seeds (docs/learning.md, "GAE
# lambda = 1"). From the repository root:
#   gnuplot docs/training/gae/learning_curves.gp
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
set xrange [0:2500]
L = 'asymmetric/base gae/lrcap_500_900 gae/lrcap_300_1000 gae/norand gae/lambda1 gae/lambda1_seed2 gae/lambda1_seed3 gae/lambda1_seed2_h128'
T = 'reference lr-cap-500-900 lr-cap-300-1000 nominal-plant lambda-1 lambda-1-seed-2 lambda-1-seed-3 lambda-1-seed-2-horizon-128'
N = words(L)
f(i) = 'docs/training/'.word(L, i).'/eval_log.csv'
plot_it = "plot for [i=1:N] f(i) using 1:($5*100) with lines lw 2 lc i title word(T, i).' success', for [i=1:N] f(i) using 1:($7*100) axes x1y2 with lines dt 2 lc i title word(T, i).' median error'"
set terminal pngcairo size 1000,600
set output 'docs/training/gae/learning_curves.png'
eval(plot_it)
set terminal svg size 1000,600
set output 'docs/training/gae/learning_curves.svg'
eval(plot_it)
