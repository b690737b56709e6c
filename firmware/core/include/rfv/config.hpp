// Firmware configuration: the one struct (rfv_config of core_c_api.h), its defaults, its check and
// its FNV-1a 32 hash (reported in Status.config_hash and Config.config_hash).
#pragma once

#include <cstddef>
#include <cstdint>

#include "rfv/core_c_api.h"

namespace rfv {

using Config = rfv_config;

static_assert(sizeof(Config) == 104, "rfv_config must stay 104 bytes without padding");
static_assert(offsetof(Config, xbee_dest_addr) == 64, "rfv_config layout");
static_assert(offsetof(Config, rate_window_max_us) == 92, "rfv_config layout");
static_assert(offsetof(Config, link_rf_payload) == 96, "rfv_config layout");
static_assert(offsetof(Config, link_probe_ms) == 102, "rfv_config layout");

// Defaults: US Digital E3-1024 encoders, wheel radius and half track of the model's set1
// (host/rfv/model/params/set1.toml: R = 0.127 m, L = 0.165 m; tests/firmware prove they agree),
// the default VN-100 mounting of the attitude contract M = [[0,1,0],[1,0,0],[0,0,-1]].
Config default_config();

// nullptr if usable, else a static one-line description of the first problem.
const char* check_config(const Config& cfg);

// FNV-1a 32 over `len` bytes.
uint32_t fnv1a32(const uint8_t* data, size_t len);

// FNV-1a 32 over the 104 little-endian configuration bytes.
uint32_t config_hash(const Config& cfg);

}  // namespace rfv
