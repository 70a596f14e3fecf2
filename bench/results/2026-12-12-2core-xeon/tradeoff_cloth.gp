# Redraw with: gnuplot tradeoff_cloth.gp (in this folder)
set terminal pngcairo size 1600,650 noenhanced font 'sans,10'
set output "tradeoff_cloth.png"
set multiplot layout 1,2 title "work-precision, cloth: 10×10 cloth patch, 0.1 m spacing, 0.01 kg per vertex, structural + shear springs of 20 N/m, pinned at two corners, falling from horizontal; 0.5 s | cpu: CPU reference (Eigen, OpenMP, 1 threads), Intel(R) Xeon(R) Processor"
unset logscale
set logscale x
set format x '1e%L'
set logscale y
set format y '1e%L'
set grid
set title "error against wall time"
set xlabel "wall time of the run (s)"
set ylabel "max position error / scale"
set key off font ',8'
plot "tradeoff_cloth.dat" index 0 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "explicit_euler float64 cpu", \
     "tradeoff_cloth.dat" index 1 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "explicit_euler float32 cpu", \
     "tradeoff_cloth.dat" index 2 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "symplectic_euler float64 cpu", \
     "tradeoff_cloth.dat" index 3 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "symplectic_euler float32 cpu", \
     "tradeoff_cloth.dat" index 4 using 1:2 with linespoints lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "verlet float64 cpu", \
     "tradeoff_cloth.dat" index 5 using 1:2 with linespoints lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 2 title "verlet float32 cpu", \
     "tradeoff_cloth.dat" index 6 using 1:2 with linespoints lc rgb '#d62728' lw 1.5 pt 7 ps 0.8 dt 1 title "rk4 float64 cpu", \
     "tradeoff_cloth.dat" index 7 using 1:2 with linespoints lc rgb '#d62728' lw 1.5 pt 7 ps 0.8 dt 2 title "rk4 float32 cpu", \
     "tradeoff_cloth.dat" index 8 using 1:2 with linespoints lc rgb '#9467bd' lw 1.5 pt 7 ps 0.8 dt 1 title "dopri5 float64 cpu", \
     "tradeoff_cloth.dat" index 9 using 1:2 with linespoints lc rgb '#9467bd' lw 1.5 pt 7 ps 0.8 dt 2 title "dopri5 float32 cpu", \
     "tradeoff_cloth.dat" index 10 using 1:2 with linespoints lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 1 title "cash_karp float64 cpu", \
     "tradeoff_cloth.dat" index 11 using 1:2 with linespoints lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 2 title "cash_karp float32 cpu", \
     "tradeoff_cloth.dat" index 12 using 1:2 with linespoints lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 1 title "implicit_euler float64 cpu", \
     "tradeoff_cloth.dat" index 13 using 1:2 with linespoints lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 2 title "implicit_euler float32 cpu", \
     "tradeoff_cloth.dat" index 14 using 1:2 with linespoints lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 1 title "dopri5 (embedded) float64 cpu", \
     "tradeoff_cloth.dat" index 15 using 1:2 with linespoints lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 2 title "dopri5 (embedded) float32 cpu", \
     "tradeoff_cloth.dat" index 16 using 1:2 with linespoints lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 1 title "cash_karp (embedded) float64 cpu", \
     "tradeoff_cloth.dat" index 17 using 1:2 with linespoints lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 2 title "cash_karp (embedded) float32 cpu", \
     "tradeoff_cloth.dat" index 18 using 1:2 with linespoints lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 1 title "rk4 (step doubling) float64 cpu", \
     "tradeoff_cloth.dat" index 19 using 1:2 with linespoints lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 2 title "rk4 (step doubling) float32 cpu"
unset logscale
set logscale x
set format x '1e%L'
set logscale y
set format y '1e%L'
set grid
set title "error against force evaluations"
set xlabel "force evaluations"
set ylabel "max position error / scale"
set key outside right top font ',8'
plot "tradeoff_cloth.dat" index 20 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "explicit_euler float64 cpu", \
     "tradeoff_cloth.dat" index 21 using 1:2 with linespoints lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "explicit_euler float32 cpu", \
     "tradeoff_cloth.dat" index 22 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "symplectic_euler float64 cpu", \
     "tradeoff_cloth.dat" index 23 using 1:2 with linespoints lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "symplectic_euler float32 cpu", \
     "tradeoff_cloth.dat" index 24 using 1:2 with linespoints lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "verlet float64 cpu", \
     "tradeoff_cloth.dat" index 25 using 1:2 with linespoints lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 2 title "verlet float32 cpu", \
     "tradeoff_cloth.dat" index 26 using 1:2 with linespoints lc rgb '#d62728' lw 1.5 pt 7 ps 0.8 dt 1 title "rk4 float64 cpu", \
     "tradeoff_cloth.dat" index 27 using 1:2 with linespoints lc rgb '#d62728' lw 1.5 pt 7 ps 0.8 dt 2 title "rk4 float32 cpu", \
     "tradeoff_cloth.dat" index 28 using 1:2 with linespoints lc rgb '#9467bd' lw 1.5 pt 7 ps 0.8 dt 1 title "dopri5 float64 cpu", \
     "tradeoff_cloth.dat" index 29 using 1:2 with linespoints lc rgb '#9467bd' lw 1.5 pt 7 ps 0.8 dt 2 title "dopri5 float32 cpu", \
     "tradeoff_cloth.dat" index 30 using 1:2 with linespoints lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 1 title "cash_karp float64 cpu", \
     "tradeoff_cloth.dat" index 31 using 1:2 with linespoints lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 2 title "cash_karp float32 cpu", \
     "tradeoff_cloth.dat" index 32 using 1:2 with linespoints lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 1 title "implicit_euler float64 cpu", \
     "tradeoff_cloth.dat" index 33 using 1:2 with linespoints lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 2 title "implicit_euler float32 cpu", \
     "tradeoff_cloth.dat" index 34 using 1:2 with linespoints lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 1 title "dopri5 (embedded) float64 cpu", \
     "tradeoff_cloth.dat" index 35 using 1:2 with linespoints lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 2 title "dopri5 (embedded) float32 cpu", \
     "tradeoff_cloth.dat" index 36 using 1:2 with linespoints lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 1 title "cash_karp (embedded) float64 cpu", \
     "tradeoff_cloth.dat" index 37 using 1:2 with linespoints lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 2 title "cash_karp (embedded) float32 cpu", \
     "tradeoff_cloth.dat" index 38 using 1:2 with linespoints lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 1 title "rk4 (step doubling) float64 cpu", \
     "tradeoff_cloth.dat" index 39 using 1:2 with linespoints lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 2 title "rk4 (step doubling) float32 cpu"
unset multiplot
