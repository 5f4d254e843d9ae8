#include "tools/teleop-demo/report.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "drivers/hand_emu/objects.hpp"

namespace teleop::demo {
namespace {

// The object's true stiffness in the estimator's configured measure (SI), from the library.
double true_ks_si(const hand_emu::HuntCrossley& o, const control::EstimatorConfig& e) {
    if (e.measure == control::StiffnessMeasure::hc_k) return o.k;
    const double x = std::pow(e.secant_torque / o.k, 1.0 / o.n);  // penetration where tau = tau_ref
    return e.secant_torque / x;
}

std::string pct(double a, double b) {  // relative change from b to a
    char buf[32];
    std::snprintf(buf, sizeof buf, "%+.0f%%", 100.0 * (a - b) / b);
    return buf;
}

}  // namespace

bool read_trials(const std::string& path, std::vector<TrialRow>* rows, std::string* error) {
    std::ifstream in(path);
    std::string line;
    if (!in || !std::getline(in, line)) {
        *error = "no trial results in " + path;
        return false;
    }
    // columns by name (rt/teleopd/master_box.cpp writes them): a new column never shifts the others
    std::vector<std::string> names;
    {
        std::stringstream hs(line);
        std::string item;
        while (std::getline(hs, item, ',')) names.push_back(item);
    }
    auto col = [&](const char* name) {
        for (std::size_t i = 0; i < names.size(); ++i) if (names[i] == name) return static_cast<int>(i);
        return -1;
    };
    const char* wanted[] = {"trial", "done", "precontact", "abort", "ks_si", "ks_paper", "ks_confidence",
                            "k_p_deg_per_m", "k_m_n_per_m", "k_m_product_n_per_m", "f_at_d_n", "squeezes",
                            "fitted", "attempts", "max_finger_force_n", "max_f_m_n", "condition"};
    int c[std::size(wanted)];
    for (std::size_t i = 0; i < std::size(wanted); ++i) {
        c[i] = col(wanted[i]);
        if (c[i] < 0) {
            *error = path + ": no column '" + wanted[i] + "'";
            return false;
        }
    }
    while (std::getline(in, line)) {
        std::vector<std::string> f;
        std::stringstream ss(line);
        std::string item;
        while (std::getline(ss, item, ',')) f.push_back(item);
        if (f.size() < names.size()) {
            *error = path + ": malformed row '" + line + "'";
            return false;
        }
        auto at = [&](int i) -> const std::string& { return f[static_cast<std::size_t>(c[i])]; };
        TrialRow r;
        r.trial = std::stoi(at(0));
        r.done = at(1) == "1";
        r.precontact = at(2);
        r.abort = at(3);
        r.ks_si = std::stod(at(4));
        r.ks_paper = std::stod(at(5));
        r.confidence = std::stod(at(6));
        r.kp_deg = std::stod(at(7));
        r.km_felt = std::stod(at(8));
        r.km_product = std::stod(at(9));
        r.f_at_d = std::stod(at(10));
        r.squeezes = std::stoi(at(11));
        r.fitted = std::stoi(at(12));
        r.attempts = std::stoi(at(13));
        r.max_force = std::stod(at(14));
        r.max_fm = std::stod(at(15));
        r.condition = at(16);
        rows->push_back(r);
    }
    return true;
}

int print_table(std::FILE* out, const config::TeleopConfig& slave, const config::TeleopConfig& master,
                const std::vector<TrialRow>& rows, double max_error) {
    const control::MappingConfig& m = master.control.mapping;
    const double k_f = master.control.force.k_f;
    hand_emu::ObjectTable objects;  // the slave's emulated world: the truth each trial is scored against
    std::string error;
    if (!hand_emu::load_objects(slave.emulation.objects_file, &objects, &error)) {
        std::fprintf(out, "%s\n", error.c_str());
        return rows.empty() ? 1 : static_cast<int>(rows.size());
    }
    // trial i ran on the i-th object of the slave's list; pair each variable trial with the
    // constant trial on the same object
    std::vector<std::size_t> var, con;
    for (std::size_t i = 0; i < rows.size(); ++i) (rows[i].condition == "constant" ? con : var).push_back(i);
    auto object_of = [&](std::size_t i) -> const hand_emu::HuntCrossley* {
        return i < slave.emulation.objects.size() ? objects.find(slave.emulation.objects[i]) : nullptr;
    };
    std::fprintf(out, "\n%-16s %8s %8s %6s %6s | %9s %9s %8s %8s | %9s %8s | %s\n", "object", "true K_s", "est K_s",
                 "error", "k_p", "felt K_m", "felt K_m", "dK_m", "dK_m", "formula", "formula", "pre-contact");
    std::fprintf(out, "%-16s %8s %8s %6s %6s | %9s %9s %8s %8s | %9s %8s |\n", "", "(paper)", "(paper)", "", "(deg/m)",
                 "variable", "constant", "variable", "constant", "k_f*k_p*K_s", "dK_m var");
    std::fprintf(out, "%-16s %8s %8s %6s %6s | %9s %9s %8s %8s | %9s %8s |\n", "", "", "", "", "", "(N/m)", "(N/m)",
                 "measured", "measured", "", "");
    int bad = 0;
    double prev_var = 0, prev_con = 0, prev_formula = 0;
    for (std::size_t j = 0; j < var.size(); ++j) {
        const TrialRow& r = rows[var[j]];
        const hand_emu::HuntCrossley* o = object_of(var[j]);
        const TrialRow* c = nullptr;
        for (std::size_t k : con)
            if (object_of(k) == o) { c = &rows[k]; break; }
        // the slave's scale: it converts K_s (aggregate_stiffness), the calibration is in its config
        const double truth = o ? slave.control.mapping.ks_to_paper(true_ks_si(*o, slave.control.estimator)) : 0.0;
        const double err = truth > 0 ? (r.ks_paper - truth) / truth : 0.0;
        const double formula = k_f * r.kp_deg * r.ks_paper;  // Eq. (12): K_m = k_f*k_p*K_s, paper-scale product
        const bool ok_var = r.done && r.precontact == "kp_set" && r.squeezes >= 3 && r.fitted >= 1 && o &&
                            std::fabs(err) <= max_error;
        const bool ok_con = c == nullptr || (c->done && c->squeezes >= 3 && c->fitted >= 1);
        bad += (ok_var ? 0 : 1) + (ok_con ? 0 : 1);
        const std::string tries = r.attempts > 1 ? " (attempt " + std::to_string(r.attempts) + ")" : "";
        const double kc = c ? c->km_felt : 0.0;
        std::fprintf(out, "%-16s %8.1f %8.1f %5.1f%% %6.0f | %9.1f %9.1f %8s %8s | %9.0f %8s | %s%s%s%s\n",
                     o ? o->label.c_str() : "?", truth, r.ks_paper, 100.0 * err, r.kp_deg, r.km_felt, kc,
                     j ? pct(r.km_felt, prev_var).c_str() : "", j && c ? pct(kc, prev_con).c_str() : "", formula,
                     j ? pct(formula, prev_formula).c_str() : "", r.precontact.c_str(), tries.c_str(),
                     r.abort == "none" ? "" : (": " + r.abort).c_str(), ok_var && ok_con ? "" : "  <- FAILED");
        prev_var = r.km_felt;
        prev_con = kc;
        prev_formula = formula;
    }
    if (var.empty()) ++bad;
    std::fprintf(out, "K_s in the paper's scale (Eq. 14 median = 400; %.2f per SI unit of the estimator's measure).\n"
                      "felt K_m: slope of the motors' force on the hand against the grip's true z, mean of the squeezes\n"
                      "(constant: k_p = %.0f deg/m, no pre-contact). dK_m: relative change from the previous (softer)\n"
                      "object; Exp. 1 found 70%% detectable. formula: k_f*k_p*K_s from the estimate, not measured.\n",
                 slave.control.mapping.ks_paper_per_si, m.kp_constant_deg_per_m);
    return bad;
}

}  // namespace teleop::demo
