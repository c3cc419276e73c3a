// The memory cap on sizes a user gives (issue 15): each sized command
// estimates what it will allocate before allocating and refuses, naming the
// flag and the memory, when that exceeds the cap. The cap is half of this
// machine's memory unless --max-memory says otherwise.
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace slgp::planner {
class Planner;
}

namespace slgp::app {

// Adds --max-memory SIZE (e.g. 512M, 8G, 1.5T; bytes without a suffix) to `command`.
void add_max_memory_option(CLI::App* command);
// The cap in bytes and where it came from ("--max-memory 8G", "half of this machine's 23.4 GiB").
uint64_t memory_cap();
std::string memory_cap_origin();
// Throws slgp::Error when `bytes` exceeds the cap: "`what` would take about 9.3 TiB of memory ...".
void check_memory(const std::string& what, double bytes);
// Planner buffers times `copies` (one per worker thread).
void check_planner_memory(const planner::Planner& planner, int copies, const std::string& where);
// "1.5 GiB", "830 MiB", "12 KiB", "512 B".
std::string format_bytes(double bytes);
// Parses "512M", "8G", "1.5T", "123456" (bytes); throws slgp::Error.
uint64_t parse_bytes(const std::string& text, const std::string& option);

}  // namespace slgp::app
