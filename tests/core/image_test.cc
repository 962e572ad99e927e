#include "terranav/core/image.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "terranav/core/opencv.h"

namespace terranav {
namespace {

TEST(Image, ConstructsFilledAndIndexes) {
  Image<uint16_t> img(5, 3, 2, 7);
  EXPECT_EQ(img.width(), 5);
  EXPECT_EQ(img.height(), 3);
  EXPECT_EQ(img.channels(), 2);
  EXPECT_EQ(img.stride(), 10);
  img(4, 2, 1) = 9;
  EXPECT_EQ(img.row(2)[9], 9);
  EXPECT_EQ(img(0, 0, 0), 7);
}

TEST(Image, PaddedStrideAndSubViewShareMemory) {
  Image<uint8_t> img(7, 5, 1, 0, 16);
  EXPECT_EQ(img.stride(), 16);
  EXPECT_FALSE(img.view().contiguous());
  ImageView<uint8_t> sub = img.view().sub(2, 1, 3, 2);
  sub(0, 0) = 42;
  EXPECT_EQ(img(2, 1), 42);
  EXPECT_THROW(img.view().sub(5, 0, 3, 1), InvalidArgument);
}

TEST(Image, CopyKeepsStrideAndIsDeep) {
  Image<float> a(4, 4, 1, 1.0f, 8);
  Image<float> b = a;
  b(1, 1) = 5;
  EXPECT_EQ(a(1, 1), 1.0f);
  EXPECT_EQ(b.stride(), 8);
  Image<float> c = std::move(b);
  EXPECT_EQ(c(1, 1), 5.0f);
  EXPECT_TRUE(b.empty());
}

TEST(Image, RejectsBadGeometry) {
  EXPECT_THROW(Image<uint8_t>(-1, 3), InvalidArgument);
  EXPECT_THROW(Image<uint8_t>(3, 3, 0), InvalidArgument);
  EXPECT_THROW(Image<uint8_t>(8, 2, 1, 0, 4), InvalidArgument);
  uint8_t buf[4];
  EXPECT_THROW(ImageView<uint8_t>(buf, 4, 1, 2), InvalidArgument);
}

TEST(Image, ZeroCopyCvMatRoundTrip) {
  Image<int16_t> img(6, 4, 1, 0, 8);
  cv::Mat m = ToCvMat(img.view());
  EXPECT_EQ(m.type(), CV_16SC1);
  EXPECT_EQ(m.step[0], 16u);
  m.at<int16_t>(2, 3) = -5;
  EXPECT_EQ(img(3, 2), -5);
  ImageView<int16_t> back = FromCvMat<int16_t>(m);
  EXPECT_EQ(back.data(), img.data());
  EXPECT_EQ(back.stride(), 8);
  EXPECT_THROW(FromCvMat<float>(m), InvalidArgument);
  cv::Mat rgb(3, 5, CV_8UC3, cv::Scalar(1, 2, 3));
  ImageView<uint8_t> v = FromCvMat<uint8_t>(rgb);
  EXPECT_EQ(v.channels(), 3);
  EXPECT_EQ(v(4, 2, 2), 3);
}

TEST(ImageView, ConstConversion) {
  Image<uint8_t> img(3, 3, 1, 4);
  ImageView<const uint8_t> cv = img.view();
  EXPECT_EQ(cv(1, 1), 4);
  CheckSameSize(cv, img.view(), "same");
  Image<uint8_t> other(2, 3);
  EXPECT_THROW(CheckSameSize(cv, other.view(), "pair"), InvalidArgument);
}

}  // namespace
}  // namespace terranav
