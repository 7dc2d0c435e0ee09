#pragma once
/// \file detection_input.h
/// \brief What the detection-based subcommands share: `--params FILE` and a detected sequence.

#include <ostream>
#include <string>

#include "cli/arguments.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/sequence/frame_store.h"

namespace stsculpt::cli {

/// The parameters of `--params FILE` (the JSON body of PUT /animations/{id}/detection), or the
/// defaults. \throw IoError, InputError naming the file.
DetectionParameters load_detection_parameters(const Arguments& a);

/// A sequence, its frame store and its detector.
struct DetectedSequence {
    explicit DetectedSequence(const std::string& seq) : store(list_sequence(seq)), detector(store) {}
    FrameStore store;
    FeatureDetector detector;
};

/// Refuses a `--frame T --vertex I` outside the sequence, before any detection runs, so that a
/// typo fails at once. \throw UsageError for the frame, NotFoundError for the vertex.
void check_frame_and_vertex(DetectedSequence& d, long long frame, long long vertex);

/// Runs detection with progress on `err`.
void run_detection(DetectedSequence& d, const DetectionParameters& p, std::ostream& err);

} // namespace stsculpt::cli
