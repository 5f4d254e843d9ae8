// The K_s scale from a calibration, not from the ground truth (issue 11 §2): the pre-contact on
// each object of the set, the median of the estimated K_s (SI, the estimator's configured measure),
// and the scale that maps the median to 400 (what the paper's authors did by choosing alpha and C
// for their objects, §4.2.2). Run on the emulated rig in lockstep (`teleop-demo --calibrate`).
#pragma once

#include <string>
#include <vector>

#include "rt/config/config.hpp"

namespace teleop::world {

struct Calibration {
    std::vector<std::string> objects;
    std::vector<double> ks_si;   // per object, the estimate the pre-contact reported
    double median_si = 0.0;
    double ks_paper_per_si = 0.0;
    std::string note;            // the config's control.mapping.ks_calibration: date, objects, values
};

// The median of xs (the mean of the two middle values for an even count); xs not empty.
double median(std::vector<double> xs);

// One pre-contact per object (variable condition), with the slave config's estimator, objects
// file and seed. False with *error when an object's pre-contact did not converge.
bool run_calibration(const config::TeleopConfig& slave, const std::vector<std::string>& objects,
                     const std::string& date, Calibration* out, std::string* error);

// The config text with [control.mapping]'s ks_paper_per_si and ks_calibration set (replaced where
// present, the table added where missing); everything else as it was.
std::string with_calibration(const std::string& config_text, const Calibration& c);

}  // namespace teleop::world
