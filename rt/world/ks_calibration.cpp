#include "rt/world/ks_calibration.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "rt/world/lockstep_rig.hpp"

namespace teleop::world {

double median(std::vector<double> xs) {
    std::sort(xs.begin(), xs.end());
    const std::size_t n = xs.size();
    return n % 2 ? xs[n / 2] : 0.5 * (xs[n / 2 - 1] + xs[n / 2]);
}

bool run_calibration(const config::TeleopConfig& slave, const std::vector<std::string>& objects,
                     const std::string& date, Calibration* out, std::string* error) {
    RigSpec spec;
    spec.objects = "[";
    for (std::size_t i = 0; i < objects.size(); ++i) spec.objects += (i ? ", \"" : "\"") + objects[i] + "\"";
    spec.objects += "]";
    spec.objects_file = slave.emulation.objects_file;
    spec.trials = static_cast<int>(objects.size());
    spec.seed = slave.emulation.seed;
    spec.demo.squeezes = 1;  // the pre-contact is the calibration; one squeeze ends the trial
    const control::ControlConfig control = slave.control;
    spec.edit_slave = [control](config::TeleopConfig& c) { c.control = control; };
    LockstepRig rig;
    if (!rig.build(spec, error)) return false;
    rt::LockstepRunner runner(spec.seed);
    rig.add_loops(runner);
    const RigRunStats st = rig.run(runner, static_cast<rt::Nanos>(objects.size()) * 60 * rt::kSecond);
    if (!st.finished) {
        *error = "calibration: the scripted operator did not finish " + std::to_string(objects.size()) + " pre-contacts";
        return false;
    }
    out->objects = objects;
    out->ks_si.clear();
    for (std::size_t i = 0; i < objects.size(); ++i) {
        const TrialResult& r = rig.demo().result(static_cast<int>(i));
        if (r.precontact != control::PreContactState::kp_set || !(r.ks_si > 0)) {
            *error = "calibration: the pre-contact on " + objects[i] + " gave no K_s (" + control::to_string(r.abort) + ")";
            return false;
        }
        out->ks_si.push_back(r.ks_si);
    }
    out->median_si = median(out->ks_si);
    out->ks_paper_per_si = 400.0 / out->median_si;
    std::ostringstream note;
    note << date << " teleop-demo --calibrate, seed " << spec.seed << ": median of";
    char buf[64];
    for (std::size_t i = 0; i < objects.size(); ++i) {
        std::snprintf(buf, sizeof buf, " %s %.4g", objects[i].c_str(), out->ks_si[i]);
        note << (i ? "," : "") << buf;
    }
    std::snprintf(buf, sizeof buf, " = %.4g (estimator measure, SI) -> 400", out->median_si);
    note << buf;
    out->note = note.str();
    return true;
}

std::string with_calibration(const std::string& text, const Calibration& c) {
    char value[64];
    std::snprintf(value, sizeof value, "%.6g", c.ks_paper_per_si);
    const std::string keys = "ks_paper_per_si = " + std::string(value) + "   # written by teleop-demo --calibrate\n" +
                             "ks_calibration = \"" + c.note + "\"\n";
    std::istringstream in(text);
    std::ostringstream out;
    bool in_mapping = false, written = false;
    for (std::string line; std::getline(in, line);) {
        const std::size_t b = line.find_first_not_of(" \t");
        const std::string t = b == std::string::npos ? "" : line.substr(b);
        if (!t.empty() && t[0] == '[') {
            in_mapping = t.rfind("[control.mapping]", 0) == 0;
            out << line << '\n';
            if (in_mapping && !written) {
                out << keys;
                written = true;
            }
            continue;
        }
        if (in_mapping && (t.rfind("ks_paper_per_si", 0) == 0 || t.rfind("ks_calibration", 0) == 0)) continue;
        out << line << '\n';
    }
    if (!written) out << "\n[control.mapping]\n" << keys;
    return out.str();
}

}  // namespace teleop::world
