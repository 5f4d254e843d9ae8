# docs/felt.png: the toy egg's squeezes at the grip before and after the fixes of docs/felt.md.
# FELT_CSV=build/felt-after.csv build/tests/test_sys_felt   (before: the same at commit fd6dd93)
# gnuplot -e "before='build/felt-before.csv'; after='build/felt-after.csv'" docs/felt.gp
set datafile separator ","
set terminal pngcairo size 1400,560
set output "docs/felt.png"
set multiplot layout 1,2
set xlabel "grip true z [m]"; set ylabel "force, Falcon N (k_f * mean F_si)"
set key top left
set title "toy egg, before: felt 270 N/m (ideal chain 550)"
plot "< awk -F, '$2==3' ".before u 4:5 w l t "ideal: object at the commanded angles", "" u 4:6 w l t "link: object at the true angles", "" u 4:8 w l t "master: F_m", "" u 4:9 w l lw 2 t "hand: motors' force (felt)"
set title "toy egg, after: felt 450 N/m (ideal chain 497)"
plot "< awk -F, '$2==3' ".after u 4:5 w l t "ideal", "" u 4:6 w l t "link", "" u 4:8 w l t "master", "" u 4:9 w l lw 2 t "hand (felt)"
unset multiplot
