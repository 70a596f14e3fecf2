# Redraw with: gnuplot amplification.gp (in this folder)
set terminal pngcairo size 1600,600 noenhanced font 'sans,10'
set output "amplification.png"
set multiplot layout 1,2 title "explicit vs implicit Euler, float64 | cpu: CPU reference (Eigen, OpenMP, 1 threads), Intel(R) Xeon(R) Processor"
unset logscale
set logscale x
set format x '1e%L'
set logscale y
set format y '1e%L'
set grid
set title "amplification per step on an undamped spring"
set xlabel "h omega"
set ylabel "|amplification| per step"
set key inside left top font ',8'
plot "amplification.dat" index 0 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "explicit_euler measured", \
     "amplification.dat" index 1 using 1:2 with lines lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "explicit_euler theory sqrt(1+(h omega)^2)", \
     "amplification.dat" index 2 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "implicit_euler measured", \
     "amplification.dat" index 3 using 1:2 with lines lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "implicit_euler theory 1/sqrt(1+(h omega)^2)"
unset logscale
set logscale x
set format x '1e%L'
set logscale y
set format y '1e%L'
set grid
set title "numerical damping of implicit Euler"
set xlabel "h omega"
set ylabel "equivalent damping ratio -ln|A| / (h omega)"
set key inside left top font ',8'
plot "amplification.dat" index 4 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "implicit_euler measured", \
     "amplification.dat" index 5 using 1:2 with lines lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "implicit_euler theory"
unset multiplot
