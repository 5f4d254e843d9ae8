// The runs of `teleop-experiment`: presentations recorded into felt banks (per condition: the
// paper's two mappings and the section 5 variants), and the live participants, whose every
// presentation is a full-stack run of its own.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "tools/experiment/bank.hpp"
#include "tools/experiment/protocols.hpp"
#include "tools/teleop-experiment/presentation.hpp"

namespace teleop::experiment_tool {

// The paper's objects: Exp. 1 (§4.1.2) and Exp. 2 in the screen's order (Fig. 9).
inline const std::vector<std::string> kExp1Objects{"ocean-ball", "water-bottle"};
inline const experiment::ObjectSet kExp2Objects{"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"};
// The sweep's names of the Exp. 2 bank's two mappings (also the delay sweep's 0 ms).
inline constexpr const char* kSweepConstant = "alpha=0 (constant)";
inline constexpr const char* kSweepEq14 = "alpha=1.5 C=-200 (Eq. 14)";

// Recorded presentations on one rig (SessionRig: started and homed once): which bank they
// belong to and their specs, in the order they run. Each spec's seed labels its run in the felt
// CSV (the rig's sensor noise is the first spec's seed, and runs on).
struct BankJob {
    std::string condition;  // exp1 | exp2 | a section 5 variant (alpha=0.75, delay=25ms, ...)
    std::vector<PresentationSpec> specs;
    std::string mapping_label;  // the felt rows' mapping when not the spec's (equal-ratio)
};

// The felt CSV (one row per squeeze): its header, a job's rows, and the banks read back from rows.
extern const char* const kFeltHeader;
std::string record_job(const BankJob& job);
void add_to_banks(const std::string& felt_rows, std::map<std::string, experiment::FeltBank>* banks);

// What a live participant does (one job: Exp. 1 on both objects, or Exp. 2 under both mappings).
struct LiveConfig {
    std::string objects_file;
    experiment::ParticipantConfig model;
    experiment::StaircaseConfig staircase;
    experiment::Exp2Config exp2;
    unsigned seed = 1;
    double ks_paper_per_si = 0;  // the run's calibration
};
std::string live_exp1(const LiveConfig& c, int participant);  // CSV rows
std::string live_exp2(const LiveConfig& c, int participant);

// The same procedures on a bank (the large N): rows for participants first..first+n-1.
std::vector<experiment::TrialRow> bank_exp1(const experiment::FeltBank& bank, const LiveConfig& c, int first, int n);
std::vector<experiment::TrialRow> bank_exp2(const experiment::FeltBank& bank, const LiveConfig& c, int first, int n,
                                            const std::vector<std::string>& mappings);

unsigned mix_seed(unsigned a, unsigned b, unsigned c = 0, unsigned d = 0) noexcept;

}  // namespace teleop::experiment_tool
