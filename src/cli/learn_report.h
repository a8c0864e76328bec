// After `texture learn`: CONCEPT/training/losses.json, the contact sheet of
// training images and CONCEPT/report.html (report/). Failures to write the page
// are warnings, never the training's.
#pragma once

#include <string>

namespace texture {
class ConceptDataset;
struct TrainReport;
}  // namespace texture

namespace texture::cli {

void record_training_report(const std::string& concept_dir, const ConceptDataset& dataset, const TrainReport& report,
                            bool quiet);

}  // namespace texture::cli
