# Learning curves of the three from-scratch runs in the heading frame (docs/learning.md, "From
# scratch in the heading frame"): deterministic success rate and median end-effector position
# error of the periodic evaluation (eval_log.csv, 256 episodes, the same controller) against
# training samples. From the repository root:
#   gnuplot docs/training/heading_frame_scratch/learning_curves.gp
set datafile separator ','
set key top left
set grid
set xlabel 'training samples [millions]'
set ylabel 'success rate [%] (deterministic, 256 episodes)'
set y2label 'median position error [cm]'
set y2tics
set ytics nomirror
set yrange [0:100]
set y2range [0:30]
L = 'tde pid indi'
f(i) = 'docs/training/heading_frame_scratch/'.word(L, i).'/eval_log.csv'
plot_it = "plot for [i=1:3] f(i) using ($3/1e6):($5*100) with linespoints lw 2 lc i title word(L, i).' success', for [i=1:3] f(i) using ($3/1e6):($7*100) axes x1y2 with lines dt 2 lc i title word(L, i).' median error'"
set terminal pngcairo size 1000,520
set output 'docs/training/heading_frame_scratch/learning_curves.png'
eval(plot_it)
set terminal svg size 1000,520
set output 'docs/training/heading_frame_scratch/learning_curves.svg'
eval(plot_it)
