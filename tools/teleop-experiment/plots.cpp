#include "tools/teleop-experiment/plots.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace teleop::experiment_tool {

void Plots::draw(const std::string& name, const std::string& script) {
    const std::string gp = dir_ + "/" + name + ".gp";
    {
        std::ofstream f(gp);
        f << "set terminal pngcairo size 800,500 font 'sans,10'\nset output '" << dir_ << "/" << name << ".png'\n"
          << script;
    }
    const std::string cmd = "gnuplot " + gp + " 2>" + dir_ + "/" + name + ".gp.log";
    if (std::system(cmd.c_str()) != 0) error_ = name + " (see " + dir_ + "/" + name + ".gp.log)";
    else written_.push_back(name + ".png");
}

std::string Plots::written() const {
    std::string s;
    for (const auto& w : written_) s += (s.empty() ? "" : " ") + w;
    return s;
}

void Plots::fig8(const std::map<int, std::pair<int, int>>& per_delta, const experiment::PsychometricFit& fit,
                 const std::string& tag) {
    const std::string dat = dir_ + "/fig8_" + tag + ".dat";
    {
        std::ofstream f(dat);
        f << "# delta_kp n correct rate\n";
        for (const auto& [d, nk] : per_delta) f << d << ' ' << nk.first << ' ' << nk.second << ' ' << static_cast<double>(nk.second) / nk.first << '\n';
    }
    std::ostringstream s;
    s << "set title 'Exp. 1: correct detections per {/Symbol D}k_p (" << tag << "), k_p = 400 deg/m'\n"
      << "set xlabel '{/Symbol D}k_p [deg/m]'\nset ylabel 'correct detection rate'\nset yrange [0:1.05]\nset grid\n"
      << "set key bottom right\nset arrow from 280,0 to 280,1.05 nohead dt 2\n";
    if (fit.converged)
        s << "m=" << fit.m << "; w=" << fit.w << "; g=" << fit.gamma << "; l=" << fit.lambda << "\n"
          << "psi(x) = g + (1-g-l)*0.5*erfc(-((x/400.0)-m)/w/sqrt(2))\n";
    s << "plot '" << dat << "' u 1:4 w p pt 7 ps 1.3 t 'detections', '' u 1:4:2 w labels offset 0,1 notitle";
    if (fit.converged) s << ", psi(x) w l lw 2 t 'ML fit (cumulative Gaussian, 2AFC)'";
    s << "\n";
    draw("fig8_" + tag, s.str());
}

void Plots::fig10(const std::map<int, int>& variable, const std::map<int, int>& constant) {
    const std::string dat = dir_ + "/fig10.dat";
    {
        std::ofstream f(dat);
        f << "# participant variable constant\n";
        for (const auto& [p, v] : variable) f << p << ' ' << v << ' ' << (constant.count(p) ? constant.at(p) : 0) << '\n';
    }
    draw("fig10", "set title 'Exp. 2: correct identification trials per participant (of 5)'\n"
                  "set style data histograms\nset style histogram clustered gap 1\nset style fill solid 0.8\n"
                  "set yrange [0:5.5]\nset xlabel 'participant'\nset ylabel 'correct trials'\nset grid y\n"
                  "plot '" + dat + "' u 2:xtic(1) t 'variable mapping', '' u 3 t 'constant mapping'\n");
}

void Plots::fig11(const std::map<std::string, std::pair<double, double>>& rates, const experiment::ObjectSet& order,
                  const std::string& tag) {
    const std::string dat = dir_ + "/fig11_" + tag + ".dat";
    {
        std::ofstream f(dat);
        f << "# object variable constant\n";
        for (const std::string& o : order)
            if (rates.count(o)) f << '"' << o << "\" " << rates.at(o).first << ' ' << rates.at(o).second << '\n';
    }
    draw("fig11_" + tag, "set title 'Exp. 2: identification rate per object (" + tag + ")'\n"
                         "set style data histograms\nset style histogram clustered gap 1\nset style fill solid 0.8\n"
                         "set yrange [0:1.05]\nset ylabel 'correct identification rate'\nset grid y\n"
                         "set arrow from graph 0, first 0.85 to graph 1, first 0.85 nohead dt 2\n"
                         "set arrow from graph 0, first 0.70 to graph 1, first 0.70 nohead dt 3\n"
                         "plot '" + dat + "' u 2:xtic(1) t 'variable mapping', '' u 3 t 'constant mapping'\n");
}

void Plots::felt(const std::map<std::string, std::map<std::string, std::pair<double, double>>>& by_mapping,
                 const experiment::ObjectSet& order) {
    const std::string dat = dir_ + "/felt_km.dat";
    {
        std::ofstream f(dat);
        f << "# index object variable_mean variable_sd constant_mean constant_sd\n";
        for (std::size_t i = 0; i < order.size(); ++i) {
            auto get = [&](const char* m) {
                const auto it = by_mapping.find(m);
                if (it == by_mapping.end() || !it->second.count(order[i])) return std::pair<double, double>{NAN, NAN};
                return it->second.at(order[i]);
            };
            const auto v = get("variable"), c = get("constant");
            f << i << " \"" << order[i] << "\" " << v.first << ' ' << v.second << ' ' << c.first << ' ' << c.second << '\n';
        }
    }
    draw("felt_km", "set title 'Felt K_m at the grip per object (mean and s.d. over squeezes, full stack)'\n"
                    "set logscale y\nset ylabel 'felt K_m [N/m]'\nset xrange [-0.5:3.5]\nset grid\nset key top left\n"
                    "plot '" + dat + "' u ($1-0.08):3:4:xtic(2) w yerrorlines pt 7 t 'variable mapping (Eq. 14)', "
                    "'' u ($1+0.08):5:6 w yerrorlines pt 5 t 'constant mapping (400 deg/m)'\n");
}

void Plots::sweep(const std::vector<std::tuple<std::string, double, double, double>>& bars) {
    const std::string dat = dir_ + "/sweep.dat";
    {
        std::ofstream f(dat);
        f << "# condition mean_rate min_rate all_correct_fraction\n";
        for (const auto& [c, m, lo, a] : bars) f << '"' << c << "\" " << m << ' ' << lo << ' ' << a << '\n';
    }
    draw("sweep", "set title 'Beyond the paper: identification with variants of the mapping (bank, large N)'\n"
                  "set style data histograms\nset style histogram clustered gap 1\nset style fill solid 0.8\n"
                  "set yrange [0:1.05]\nset xtics rotate by -30\nset grid y\nset key outside bottom center horizontal\n"
                  "plot '" + dat + "' u 2:xtic(1) t 'mean rate over objects', '' u 3 t 'worst object', '' u 4 t 'participants all correct'\n");
}

void Plots::delay(const std::map<std::string, std::map<double, std::pair<double, double>>>& by_mapping) {
    const std::string dat = dir_ + "/delay.dat";
    {
        std::ofstream f(dat);
        f << "# one_way_delay_ms variable_mean variable_worst constant_mean constant_worst\n";
        const auto& v = by_mapping.count("variable") ? by_mapping.at("variable") : std::map<double, std::pair<double, double>>{};
        const auto& c = by_mapping.count("constant") ? by_mapping.at("constant") : std::map<double, std::pair<double, double>>{};
        for (const auto& [ms, vr] : v)
            if (const auto it = c.find(ms); it != c.end())
                f << ms << ' ' << vr.first << ' ' << vr.second << ' ' << it->second.first << ' ' << it->second.second << '\n';
    }
    draw("delay", "set title 'Beyond the paper: identification against one-way link delay (bank, large N)'\n"
                  "set xlabel 'one-way link delay [ms]'\nset ylabel 'identification rate'\nset yrange [0:1.05]\n"
                  "set xrange [-2:52]\nset grid\nset key top right\nset arrow from -2,0.25 to 52,0.25 nohead dt 3\n"
                  "plot '" + dat + "' u 1:2 w linespoints pt 7 lc 1 t 'variable (Eq. 14): mean over objects', "
                  "'' u 1:3 w linespoints pt 6 dt 2 lc 1 t 'variable: worst object', "
                  "'' u 1:4 w linespoints pt 5 lc 2 t 'constant (400 deg/m): mean', "
                  "'' u 1:5 w linespoints pt 4 dt 2 lc 2 t 'constant: worst object'\n");
}

}  // namespace teleop::experiment_tool
