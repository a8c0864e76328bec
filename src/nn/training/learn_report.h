// After `texture learn`: CONCEPT/training/losses.json, the contact sheet of
// training images and CONCEPT/report.html (report/). Failures to write the page
// are warnings, never the training's.
#pragma once

#include <string>

namespace texture {
class ConceptDataset;
class PhotoDataset;
struct TrainReport;
}  // namespace texture

namespace texture {

// From a mesh: the sheet shows renders of the data set, spread over its
// directions.
void record_training_report(const std::string& concept_dir, const ConceptDataset& dataset, const TrainReport& report,
                            bool quiet);

// `learn --images`: the sheet shows the photos as given (as displayed), and
// the page lists them (file, size, mask source, direction label).
void record_training_report(const std::string& concept_dir, const PhotoDataset& dataset, const TrainReport& report,
                            bool quiet);

}  // namespace texture
