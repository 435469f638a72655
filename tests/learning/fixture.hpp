#pragma once
// Reader of the PyTorch fixtures in tests/data/learning (make_fixtures.py): named float64
// arrays; a batch is stored sample by sample, i.e. as a column-major (features x n) matrix.
#include <Eigen/Core>
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#ifndef AEROMANIP_LEARNING_DATA_DIR
#error "AEROMANIP_LEARNING_DATA_DIR must name tests/data/learning"
#endif

namespace learning_test {

using Fixture = std::map<std::string, std::vector<double>>;

inline Fixture read_fixture(const std::string& name) {
  Fixture out;
  std::ifstream f(std::string(AEROMANIP_LEARNING_DATA_DIR) + "/" + name, std::ios::binary);
  while (f) {
    std::uint32_t len = 0;
    if (!f.read(reinterpret_cast<char*>(&len), 4)) break;
    std::string key(len, '\0');
    f.read(&key[0], std::streamsize(len));
    std::uint32_t count = 0;
    f.read(reinterpret_cast<char*>(&count), 4);
    std::vector<double> v(count);
    f.read(reinterpret_cast<char*>(v.data()), std::streamsize(8 * std::size_t(count)));
    if (!f) break;
    out[key] = std::move(v);
  }
  return out;
}

/// (rows x cols) column-major matrix from a stored array of cols samples of rows features.
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> batch(const std::vector<double>& v,
                                                            Eigen::Index rows) {
  const Eigen::Index cols = Eigen::Index(v.size()) / rows;
  return Eigen::Map<const Eigen::MatrixXd>(v.data(), rows, cols).cast<Scalar>();
}

template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, 1> vec(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), Eigen::Index(v.size())).cast<Scalar>();
}

inline std::vector<int> ints(const std::vector<double>& v) {
  return std::vector<int>(v.begin(), v.end());
}

}  // namespace learning_test
