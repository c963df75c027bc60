#pragma once
// MODEL_CARD.md text for a trained task model (models/zoo/<task>/<version>/MODEL_CARD.md):
// provenance (task, gripper, created time, data hash, options), the evaluation of paper 002 §3.2
// (LMNN vs Euclidean k-NN accuracy over random splits, pooled confusion matrix), the most
// relevant features by LMNN weight (mean +- sd over splits, Fig. 7), the Welch t-test table and
// selected metrics (003 §V.C), PCA explained variance, GP hyperparameters and AUC (003 §V).

#include <string>

#include "models/task/trainer.h"

namespace graspd::models {

/// @param top_features how many features to list by LMNN weight.
std::string ModelCardMarkdown(const TrainedTaskModel& model, const TrainingReport& report, int top_features = 15);

}  // namespace graspd::models
