// teleop-plot: turns a telemetry CSV (teleop-telemetry --csv, one channel) into a PNG with gnuplot,
// for a person to look at. Columns are named as in the CSV header (without the unit); time on
// the x axis is t_ns, shown in seconds from the first row.
//
//   teleop-plot --csv slave.csv --out forces.png --y f1,f2,f3 [--y2 ks_paper] [--title T]
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rt/version.hpp"

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::stringstream in(s);
    std::string item;
    while (std::getline(in, item, sep)) out.push_back(item);
    return out;
}

std::string bare(const std::string& header) {  // "f1 [N]" -> "f1"
    const auto sp = header.find(" [");
    return sp == std::string::npos ? header : header.substr(0, sp);
}

// --help: to stdout, exit 0; a mistake: to stderr with why, exit 2.
int usage(const char* why, std::FILE* to = stderr) {
    if (why) std::fprintf(stderr, "teleop-plot: %s\n", why);
    std::fprintf(to, "usage: teleop-plot --csv FILE --out PNG --y COL[,COL...] [--y2 COL[,COL...]] [--title T]\n"
                     "       teleop-plot --help | --version\n");
    return to == stdout ? 0 : 2;
}

// gnuplot's 1-based column for each name, or an error naming the one missing.
bool columns(const std::vector<std::string>& header, const std::string& list, std::vector<int>* out,
             std::vector<std::string>* labels, std::string* missing) {
    for (const std::string& name : split(list, ',')) {
        int col = 0;
        for (std::size_t i = 0; i < header.size(); ++i)
            if (bare(header[i]) == name) col = static_cast<int>(i) + 1;
        if (col == 0) { *missing = name; return false; }
        out->push_back(col);
        labels->push_back(header[static_cast<std::size_t>(col - 1)]);
    }
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_version(argc, argv, "teleop-plot")) return 0;
    if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) return usage(nullptr, stdout);
    std::string csv, png, y, y2, title;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (i + 1 >= argc) return usage("every option takes a value");
        const std::string v = argv[++i];
        if (a == "--csv") csv = v;
        else if (a == "--out") png = v;
        else if (a == "--y") y = v;
        else if (a == "--y2") y2 = v;
        else if (a == "--title") title = v;
        else return usage("unknown option");
    }
    if (csv.empty() || png.empty() || y.empty()) return usage("--csv, --out and --y are required");

    std::ifstream in(csv);
    std::string first, second;
    if (!in || !std::getline(in, first)) {
        std::fprintf(stderr, "teleop-plot: cannot read %s\n", csv.c_str());
        return 1;
    }
    if (!std::getline(in, second)) {
        std::fprintf(stderr, "teleop-plot: %s has a header but no samples\n", csv.c_str());
        return 1;
    }
    const std::vector<std::string> header = split(first, ',');
    int t_col = 0;
    for (std::size_t i = 0; i < header.size(); ++i)
        if (bare(header[i]) == "t_ns") t_col = static_cast<int>(i) + 1;
    if (t_col == 0) {
        std::fprintf(stderr, "teleop-plot: %s has no t_ns column\n", csv.c_str());
        return 1;
    }
    const double t0 = std::strtod(split(second, ',')[static_cast<std::size_t>(t_col - 1)].c_str(), nullptr);
    std::vector<int> c1, c2;
    std::vector<std::string> l1, l2;
    std::string missing;
    if (!columns(header, y, &c1, &l1, &missing) || (!y2.empty() && !columns(header, y2, &c2, &l2, &missing))) {
        std::fprintf(stderr, "teleop-plot: %s has no column '%s'\n", csv.c_str(), missing.c_str());
        return 1;
    }

    std::ostringstream g;
    g << "set terminal pngcairo size 1200,500 font 'sans,10'\nset output '" << png << "'\n"
      << "set datafile separator ','\nset key outside right\nset grid\nset xlabel 'time [s]'\n"
      << "set title '" << (title.empty() ? csv : title) << "' noenhanced\n";
    if (!c2.empty()) g << "set y2tics\nset ytics nomirror\n";
    g << "plot ";
    auto series = [&](const std::vector<int>& cols, const std::vector<std::string>& labels, const char* axes) {
        for (std::size_t i = 0; i < cols.size(); ++i) {
            if (g.tellp() > 0 && g.str().back() != ' ') g << ", ";
            g << "'" << csv << "' every ::1 using (($" << t_col << "-" << std::fixed << t0 << ")*1e-9):" << cols[i]
              << " with lines axes " << axes << " title '" << labels[i] << "' noenhanced";
        }
    };
    series(c1, l1, "x1y1");
    series(c2, l2, "x1y2");
    g << "\n";

    FILE* p = popen("gnuplot", "w");
    if (p == nullptr) {
        std::fprintf(stderr, "teleop-plot: cannot run gnuplot (install gnuplot-nox: make deps)\n");
        return 1;
    }
    std::fputs(g.str().c_str(), p);
    const int rc = pclose(p);
    if (rc != 0) {
        std::fprintf(stderr, "teleop-plot: gnuplot failed (exit %d) for %s\n", rc, png.c_str());
        return 1;
    }
    return 0;
}
