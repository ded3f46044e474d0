#include "height_png.h"

#include "spm/sim/lattice_analysis.h"
#include "spm/sim/stm_image.h"

namespace spm::image_stage {

std::string HeightPng(const cv::Mat& height, double x_min, double x_max, double y_min, double y_max, int scale) {
  sim::StmImage img;
  img.current = height;
  img.x_min = x_min;
  img.x_max = x_max;
  img.y_min = y_min;
  img.y_max = y_max;
  sim::PngOptions png;
  png.scale = scale;
  return sim::EncodePng(img, png);
}

}  // namespace spm::image_stage
