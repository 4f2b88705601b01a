#pragma once
// Several images resampled with one map, as cv::remap would (the background stack's carry into the
// current frame, segmentation.hpp; Motion2D's warps of an image and its gradients, motion2d.hpp).
#include <opencv2/core.hpp>
#include <span>

namespace panohead::perception {

// The taps of each pixel are decoded once for every image: gray_dst[k] = gain·src(M(p)) + offset of
// gray_src[k] (CV_32FC1; cv::remap(INTER_LINEAR, BORDER_WRAP) then the gain/offset, bit for bit) where
// inside (CV_8UC1) is set, NaN elsewhere; mask_dst[k] = cv::remap(mask_src[k] (CV_8UC1), near_xy,
// INTER_NEAREST, BORDER_WRAP). M is the fixed-point map of cv::convertMaps(..., CV_16SC2, false)
// (xy, frac), near_xy that of cv::convertMaps(..., CV_16SC2, true) (may be empty without masks). A
// destination is written in place when it is not shared and not a source (so buffers can be
// recycled from frame to frame), else allocated. Where the map is smooth (runs of pixels whose taps
// all advance by one) the sources are read as arrays (vectorised).
void carry_stack_frames(std::span<const cv::Mat> gray_src, std::span<cv::Mat> gray_dst, std::span<const cv::Mat> mask_src,
                        std::span<cv::Mat> mask_dst, const cv::Mat& xy, const cv::Mat& frac, const cv::Mat& near_xy,
                        const cv::Mat& inside, float gain, float offset);

}  // namespace panohead::perception
