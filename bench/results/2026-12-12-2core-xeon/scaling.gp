# Redraw with: gnuplot scaling.gp (in this folder)
set terminal pngcairo size 1600,600 noenhanced font 'sans,10'
set output "scaling.png"
set multiplot layout 1,2 title "scaling | cpu: CPU reference (Eigen, OpenMP, 1 threads), Intel(R) Xeon(R) Processor"
unset logscale
set logscale x
set format x '1e%L'
set logscale y
set format y '1e%L'
set grid
set title "whole step time (symplectic Euler)"
set xlabel "particles"
set ylabel "seconds per step"
set key inside left top font ',8'
plot "scaling.dat" index 0 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "particles cpu float64", \
     "scaling.dat" index 1 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "particles cpu float32", \
     "scaling.dat" index 2 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "springs cpu float64", \
     "scaling.dat" index 3 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "springs cpu float32"
unset logscale
set logscale x
set format x '1e%L'
set logscale y
set format y '1e%L'
set grid
set title "throughput"
set xlabel "particles"
set ylabel "particle-steps per second"
set key inside left bottom font ',8'
plot "scaling.dat" index 4 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "particles cpu float64", \
     "scaling.dat" index 5 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "particles cpu float32", \
     "scaling.dat" index 6 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "springs cpu float64", \
     "scaling.dat" index 7 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "springs cpu float32"
unset multiplot
