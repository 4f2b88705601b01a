// Test helper for the pytest suites (Python here has no OpenCV):
//   perception_video_tool write DIR OUT.avi FPS [REPEAT]  DIR/*.png (sorted) -> MJPG AVI, each frame REPEAT times
//   perception_video_tool info FILE [DIR]                  reads every frame with VideoCapture, prints JSON
//                                                          (and writes frame k as DIR/k.png)
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  if (a.size() >= 4 && a[0] == "write") {
    std::vector<fs::path> pngs;
    for (const auto& e : fs::directory_iterator(a[1]))
      if (e.path().extension() == ".png") pngs.push_back(e.path());
    std::sort(pngs.begin(), pngs.end());
    const int repeat = a.size() >= 5 ? std::stoi(a[4]) : 1;
    cv::VideoWriter w;
    for (const auto& p : pngs) {
      const cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
      if (img.empty()) {
        std::cerr << "video_tool: cannot read " << p << "\n";
        return 1;
      }
      if (!w.isOpened() && !w.open(a[2], cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), std::stod(a[3]), img.size())) {
        std::cerr << "video_tool: cannot write " << a[2] << "\n";
        return 1;
      }
      for (int r = 0; r < repeat; ++r) w.write(img);
    }
    std::cout << "{\"written\": " << pngs.size() * static_cast<std::size_t>(repeat) << "}\n";
    return pngs.empty() ? 1 : 0;
  }
  if ((a.size() == 2 || a.size() == 3) && a[0] == "info") {
    cv::VideoCapture cap(a[1]);
    if (!cap.isOpened()) {
      std::cout << "{\"opened\": false}\n";
      return 1;
    }
    int frames = 0, width = 0, height = 0;
    cv::Mat img;
    while (cap.read(img)) {
      if (frames == 0) width = img.cols, height = img.rows;
      if (img.cols != width || img.rows != height) width = height = -1;  // sizes differ between frames
      if (a.size() == 3 && !cv::imwrite(a[2] + "/" + std::to_string(frames) + ".png", img)) {
        std::cerr << "video_tool: cannot write into " << a[2] << "\n";
        return 1;
      }
      ++frames;
    }
    std::cout << "{\"opened\": true, \"frames\": " << frames << ", \"width\": " << width << ", \"height\": " << height
              << ", \"fps\": " << cap.get(cv::CAP_PROP_FPS) << ", \"backend\": \"" << cap.getBackendName() << "\"}\n";
    return 0;
  }
  std::cerr << "usage: perception_video_tool write DIR OUT.avi FPS [REPEAT] | info FILE [DIR]\n";
  return 2;
}
