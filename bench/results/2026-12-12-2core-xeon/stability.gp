# Redraw with: gnuplot stability.gp (in this folder)
set terminal pngcairo size 1800,700 noenhanced font 'sans,10'
set output "stability.png"
set multiplot layout 1,2 title "stability limits of the explicit schemes | cpu: CPU reference (Eigen, OpenMP, 1 threads), Intel(R) Xeon(R) Processor"
unset logscale
set logscale x
set format x '1e%L'
set logscale y
set format y '1e%L'
set grid
set title "largest stable dt (points: measured; lines: theory)"
set xlabel "|lambda| = sqrt(K/m) or mu/m (1/s)"
set ylabel "largest stable dt (s)"
set key inside right top font ',8'
plot "stability.dat" index 0 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring symplectic_euler float64 cpu", \
     "stability.dat" index 1 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring symplectic_euler float32 cpu", \
     "stability.dat" index 2 using 1:2 with lines lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring symplectic_euler theory", \
     "stability.dat" index 3 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring verlet float64 cpu", \
     "stability.dat" index 4 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring verlet float32 cpu", \
     "stability.dat" index 5 using 1:2 with lines lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring verlet theory", \
     "stability.dat" index 6 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring rk4 float64 cpu", \
     "stability.dat" index 7 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring rk4 float32 cpu", \
     "stability.dat" index 8 using 1:2 with lines lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring rk4 theory", \
     "stability.dat" index 9 using 1:2 with points lc rgb '#d62728' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring dopri5 float64 cpu", \
     "stability.dat" index 10 using 1:2 with points lc rgb '#d62728' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring dopri5 float32 cpu", \
     "stability.dat" index 11 using 1:2 with points lc rgb '#9467bd' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring cash_karp float64 cpu", \
     "stability.dat" index 12 using 1:2 with points lc rgb '#9467bd' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring cash_karp float32 cpu", \
     "stability.dat" index 13 using 1:2 with points lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 1 title "damper explicit_euler float64 cpu", \
     "stability.dat" index 14 using 1:2 with points lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 2 title "damper explicit_euler float32 cpu", \
     "stability.dat" index 15 using 1:2 with lines lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 1 title "damper explicit_euler theory", \
     "stability.dat" index 16 using 1:2 with points lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 1 title "damper symplectic_euler float64 cpu", \
     "stability.dat" index 17 using 1:2 with points lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 2 title "damper symplectic_euler float32 cpu", \
     "stability.dat" index 18 using 1:2 with lines lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 1 title "damper symplectic_euler theory", \
     "stability.dat" index 19 using 1:2 with points lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 1 title "damper verlet float64 cpu", \
     "stability.dat" index 20 using 1:2 with points lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 2 title "damper verlet float32 cpu", \
     "stability.dat" index 21 using 1:2 with lines lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 1 title "damper verlet theory", \
     "stability.dat" index 22 using 1:2 with points lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 1 title "damper rk4 float64 cpu", \
     "stability.dat" index 23 using 1:2 with points lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 2 title "damper rk4 float32 cpu", \
     "stability.dat" index 24 using 1:2 with lines lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 1 title "damper rk4 theory", \
     "stability.dat" index 25 using 1:2 with points lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 1 title "damper dopri5 float64 cpu", \
     "stability.dat" index 26 using 1:2 with points lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 2 title "damper dopri5 float32 cpu", \
     "stability.dat" index 27 using 1:2 with lines lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 1 title "damper dopri5 theory", \
     "stability.dat" index 28 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "damper cash_karp float64 cpu", \
     "stability.dat" index 29 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "damper cash_karp float32 cpu", \
     "stability.dat" index 30 using 1:2 with lines lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "damper cash_karp theory", \
     "stability.dat" index 31 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "damped_spring_zeta0.1 explicit_euler float64 cpu", \
     "stability.dat" index 32 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "damped_spring_zeta0.1 explicit_euler float32 cpu", \
     "stability.dat" index 33 using 1:2 with lines lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "damped_spring_zeta0.1 explicit_euler theory", \
     "stability.dat" index 34 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "damped_spring_zeta2 explicit_euler float64 cpu", \
     "stability.dat" index 35 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 2 title "damped_spring_zeta2 explicit_euler float32 cpu", \
     "stability.dat" index 36 using 1:2 with lines lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "damped_spring_zeta2 explicit_euler theory"
unset logscale
set logscale x
set format x '1e%L'
set format y '%g'
set grid
set title "measured / theory"
set xlabel "|lambda| (1/s)"
set ylabel "measured h|lambda| / theory"
set key off font ',8'
plot "stability.dat" index 37 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring symplectic_euler float64 cpu", \
     "stability.dat" index 38 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring symplectic_euler float32 cpu", \
     "stability.dat" index 39 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring verlet float64 cpu", \
     "stability.dat" index 40 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring verlet float32 cpu", \
     "stability.dat" index 41 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "undamped_spring rk4 float64 cpu", \
     "stability.dat" index 42 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 2 title "undamped_spring rk4 float32 cpu", \
     "stability.dat" index 43 using 1:2 with points lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 1 title "damper explicit_euler float64 cpu", \
     "stability.dat" index 44 using 1:2 with points lc rgb '#8c564b' lw 1.5 pt 7 ps 0.8 dt 2 title "damper explicit_euler float32 cpu", \
     "stability.dat" index 45 using 1:2 with points lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 1 title "damper symplectic_euler float64 cpu", \
     "stability.dat" index 46 using 1:2 with points lc rgb '#e377c2' lw 1.5 pt 7 ps 0.8 dt 2 title "damper symplectic_euler float32 cpu", \
     "stability.dat" index 47 using 1:2 with points lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 1 title "damper verlet float64 cpu", \
     "stability.dat" index 48 using 1:2 with points lc rgb '#7f7f7f' lw 1.5 pt 7 ps 0.8 dt 2 title "damper verlet float32 cpu", \
     "stability.dat" index 49 using 1:2 with points lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 1 title "damper rk4 float64 cpu", \
     "stability.dat" index 50 using 1:2 with points lc rgb '#bcbd22' lw 1.5 pt 7 ps 0.8 dt 2 title "damper rk4 float32 cpu", \
     "stability.dat" index 51 using 1:2 with points lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 1 title "damper dopri5 float64 cpu", \
     "stability.dat" index 52 using 1:2 with points lc rgb '#17becf' lw 1.5 pt 7 ps 0.8 dt 2 title "damper dopri5 float32 cpu", \
     "stability.dat" index 53 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 1 title "damper cash_karp float64 cpu", \
     "stability.dat" index 54 using 1:2 with points lc rgb '#1f77b4' lw 1.5 pt 7 ps 0.8 dt 2 title "damper cash_karp float32 cpu", \
     "stability.dat" index 55 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 1 title "damped_spring_zeta0.1 explicit_euler float64 cpu", \
     "stability.dat" index 56 using 1:2 with points lc rgb '#ff7f0e' lw 1.5 pt 7 ps 0.8 dt 2 title "damped_spring_zeta0.1 explicit_euler float32 cpu", \
     "stability.dat" index 57 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 1 title "damped_spring_zeta2 explicit_euler float64 cpu", \
     "stability.dat" index 58 using 1:2 with points lc rgb '#2ca02c' lw 1.5 pt 7 ps 0.8 dt 2 title "damped_spring_zeta2 explicit_euler float32 cpu"
unset multiplot
