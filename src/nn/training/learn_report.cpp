#include "nn/training/learn_report.h"

#include <cstdio>
#include <functional>
#include <vector>

#include "report/run_report.h"
#include "report/training_record.h"
#include "transfer/dataset.h"
#include "transfer/photo_dataset.h"
#include "nn/training/trainer.h"

namespace texture {
namespace {

constexpr int kSheetImages = 16;  // a mesh's data set: evenly spread over it (all directions)

// `sheet` makes the contact sheet's images (and any other record) inside the
// try: a failure there is a warning too.
void record(const std::string& concept_dir, const TrainReport& report, bool quiet,
            const std::function<std::vector<Image>()>& sheet) {
  try {
    const auto first = report.steps_done - static_cast<std::int64_t>(report.losses.size());
    report::append_training_losses(concept_dir, first, report.losses);
    report::save_contact_sheet(concept_dir, sheet());
    report::write_concept_report(concept_dir);
  } catch (const std::exception& e) {
    if (!quiet)
      std::fprintf(stderr, "report: warning: %s (rebuild the page with `texture report %s`)\n", e.what(),
                   concept_dir.c_str());
  }
}

}  // namespace

void record_training_report(const std::string& concept_dir, const ConceptDataset& dataset, const TrainReport& report,
                            bool quiet) {
  record(concept_dir, report, quiet, [&dataset] {
    std::vector<Image> images;
    const int n = dataset.size();
    const int shown = n < kSheetImages ? n : kSheetImages;
    for (int i = 0; i < shown; ++i)
      images.push_back(dataset.sample(static_cast<int>(static_cast<long long>(i) * n / shown)).image);
    return images;
  });
}

void record_training_report(const std::string& concept_dir, const PhotoDataset& dataset, const TrainReport& report,
                            bool quiet) {
  record(concept_dir, report, quiet, [&dataset, &concept_dir] {
    // Every photo: they are few (the data set is a handful of shots), and the
    // user wants to see that each one was read the right way up.
    std::vector<Image> images;
    std::vector<report::TrainingPhoto> listed;
    for (const Photo& p : dataset.photos()) {
      images.push_back(p.rgb);
      listed.push_back({p.path, p.mask_source, p.direction, p.rgb.width, p.rgb.height});
    }
    report::save_training_photos(concept_dir, listed);
    return images;
  });
}

}  // namespace texture
