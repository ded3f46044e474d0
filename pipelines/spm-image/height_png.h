#pragma once
// PNG bytes of a height image for spm-image's AFM subcommands.
#include <opencv2/core.hpp>
#include <string>

namespace spm::image_stage {

/// PNG of a height image through the STM stage's encoder (grey, linear from the image's minimum
/// to its maximum), magnified `scale` times. EncodePng takes an StmImage; its extents are only
/// used for overlays, which these images do not have, so any consistent unit may be passed.
std::string HeightPng(const cv::Mat& height, double x_min, double x_max, double y_min, double y_max, int scale);

}  // namespace spm::image_stage
