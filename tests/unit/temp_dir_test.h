// A test fixture with a fresh folder of its own, removed when the test
// ends: for the tests that write small scene, mesh, texture or image files.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace rt_test {

class TempDirTest : public ::testing::Test {
protected:
    void SetUp() override {
        // Suite, test and process in the name: tests of one binary, or of
        // ctest jobs running side by side, never share a folder.
        const ::testing::TestInfo *info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = std::filesystem::temp_directory_path() / ("rt_test_" + std::to_string(getpid()) + "_" +
                                                         info->test_suite_name() + "_" + info->name());
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override {
        std::error_code ignored;
        std::filesystem::remove_all(dir_, ignored);
    }
    // `name` inside the folder.
    std::string path(const std::string &name) const { return (dir_ / name).string(); }
    // Writes `bytes` as the file `name` (folders made as needed); returns its path.
    std::string write(const std::string &name, const std::string &bytes) const {
        std::filesystem::path file = dir_ / name;
        std::filesystem::create_directories(file.parent_path());
        std::ofstream(file, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
        return file.string();
    }
    static std::string readBytes(const std::filesystem::path &file) {
        std::ifstream in(file, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    std::filesystem::path dir_;
};

}  // namespace rt_test
