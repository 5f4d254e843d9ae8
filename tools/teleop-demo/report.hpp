// The demo's table: per object of Exp. 2, true and estimated K_s, k_p (Eq. 14), and the feedback
// stiffness K_m with variable and constant mapping, next to what the scripted operator felt.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "rt/config/config.hpp"

namespace teleop::demo {

struct TrialRow {
    int trial = 0;
    bool done = false;
    std::string precontact, abort;
    double ks_si = 0, ks_paper = 0, confidence = 0, kp_deg = 0, km_felt = 0, km_product = 0, f_at_d = 0;
    int squeezes = 0, fitted = 0, attempts = 0;
    double max_force = 0, max_fm = 0;
};

// Reads teleopd's --results CSV; false with *error when it is missing or malformed.
bool read_trials(const std::string& path, std::vector<TrialRow>* rows, std::string* error);

// Prints the table for the slave's object list; returns the number of trials that failed a check
// (pre-contact without k_p, fewer than three squeezes, estimate off by more than max_error).
int print_table(std::FILE* out, const config::TeleopConfig& slave, const config::TeleopConfig& master,
                const std::vector<TrialRow>& rows, double max_error);

}  // namespace teleop::demo
