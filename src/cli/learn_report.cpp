#include "cli/learn_report.h"

#include <cstdio>
#include <vector>

#include "report/run_report.h"
#include "report/training_record.h"
#include "transfer/dataset.h"
#include "transfer/trainer.h"

namespace texture::cli {

void record_training_report(const std::string& concept_dir, const ConceptDataset& dataset, const TrainReport& report,
                            bool quiet) {
  constexpr int kSheetImages = 16;  // evenly spread over the data set (all directions)
  try {
    const auto first = report.steps_done - static_cast<std::int64_t>(report.losses.size());
    report::append_training_losses(concept_dir, first, report.losses);
    std::vector<Image> images;
    const int n = dataset.size();
    const int shown = n < kSheetImages ? n : kSheetImages;
    for (int i = 0; i < shown; ++i)
      images.push_back(dataset.sample(static_cast<int>(static_cast<long long>(i) * n / shown)).image);
    report::save_contact_sheet(concept_dir, images);
    report::write_concept_report(concept_dir);
  } catch (const std::exception& e) {
    if (!quiet)
      std::fprintf(stderr, "report: warning: %s (rebuild the page with `texture report %s`)\n", e.what(),
                   concept_dir.c_str());
  }
}

}  // namespace texture::cli
