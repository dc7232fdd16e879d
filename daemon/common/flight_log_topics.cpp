#include "daemon/common/flight_log_topics.hpp"

#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>

#include "core/log/mcap_format.hpp"

namespace fbpf::flightlog {

namespace {

using nlohmann::json;

// A topic's JSON Schema from its fields: name and JSON type ("number", "integer", "boolean",
// "string", "vec2", "vec3", "strings", "object").
json schema(std::string_view title, std::string_view description,
            std::initializer_list<std::pair<const char*, const char*>> fields) {
  json properties = json::object();
  for (const auto& [name, type] : fields) {
    const std::string_view t = type;
    if (t == "vec2" || t == "vec3") {
      const int n = t == "vec2" ? 2 : 3;
      properties[name] = {{"type", "array"},
                          {"items", {{"type", {"number", "null"}}}},
                          {"minItems", n},
                          {"maxItems", n}};
    } else if (t == "strings") {
      properties[name] = {{"type", "array"}, {"items", {{"type", "string"}}}};
    } else if (t == "number") {
      properties[name] = {{"type", {"number", "null"}}};
    } else {
      properties[name] = {{"type", type}};
    }
  }
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", title},
          {"description", description},
          {"type", "object"},
          {"properties", properties}};
}

std::array<FlightTopicSpec, kTopicCount> make_topics() {
  return {{
      {"/config", schema("fbpf.Config", "the configuration in force when the flight started",
                         {{"version", "string"},
                          {"config_file", "string"},
                          {"config_toml", "string"},
                          {"radio_uri", "string"},
                          {"mocap_uri", "string"},
                          {"camera_uri", "string"},
                          {"tuning", "object"},
                          {"wall_offset_ns", "integer"}})},
      {"/control",
       schema("fbpf.Control", "one 100 Hz control step: state and the controller's telemetry",
              {{"t_ns", "integer"},
               {"state", "string"},
               {"sub_state", "string"},
               {"failsafes", "strings"},
               {"pose_valid", "boolean"},
               {"position_m", "vec3"},
               {"velocity_mps", "vec3"},
               {"yaw_rad", "number"},
               {"position_sp_m", "vec3"},
               {"velocity_sp_mps", "vec3"},
               {"v_g_mps", "vec2"},
               {"v_f", "vec2"},
               {"v_f_present", "boolean"},
               {"v_bar", "vec2"},
               {"lambda", "number"},
               {"goal_distance_m", "number"},
               {"step_ns", "integer"}})},
      {"/setpoint", schema("fbpf.Setpoint", "the setpoint sent to the vehicle this step",
                           {{"t_ns", "integer"},
                            {"kind", "string"},
                            {"roll_rad", "number"},
                            {"pitch_rad", "number"},
                            {"yaw_rate_rad_s", "number"},
                            {"thrust", "integer"},
                            {"velocity_mps", "vec3"}})},
      {"/pose",
       schema("fbpf.Pose", "a motion-capture pose of the vehicle, as the control thread took it",
              {{"t_ns", "integer"},
               {"frame", "integer"},
               {"tracking_valid", "boolean"},
               {"position_m", "vec3"},
               {"orientation_xyzw", "array"},
               {"t_receive_ns", "integer"},
               {"mean_error_m", "number"}})},
      {"/vision", schema("fbpf.Vision", "a tracker result, as the control thread took it",
                         {{"t_ns", "integer"},
                          {"stamp_ns", "integer"},
                          {"frame_index", "integer"},
                          {"sequence", "integer"},
                          {"inliers", "integer"},
                          {"tracked", "integer"},
                          {"detected", "integer"},
                          {"lost", "boolean"},
                          {"process_ns", "integer"},
                          {"age_ns", "integer"}})},
      {"/event",
       schema("fbpf.Event",
              "a flight controller event: state changes, commands accepted or rejected, failsafes",
              {{"t_ns", "integer"},
               {"kind", "string"},
               {"from", "string"},
               {"to", "string"},
               {"reason", "string"},
               {"command", "string"},
               {"command_id", "integer"},
               {"failsafe", "string"}})},
      {"/command",
       schema("fbpf.Command", "an operator's command or setting, with the peer that sent it",
              {{"t_ns", "integer"},
               {"command", "string"},
               {"uid", "integer"},
               {"pid", "integer"},
               {"command_id", "integer"},
               {"x_m", "number"},
               {"y_m", "number"},
               {"z_m", "number"},
               {"height_m", "number"},
               {"key", "string"},
               {"value", "number"}})},
      {"/link",
       schema("fbpf.Link", "the radio link's counters and the daemon's rates, once a second",
              {{"t_ns", "integer"},
               {"connected", "boolean"},
               {"setpoints_sent", "integer"},
               {"setpoints_dropped", "integer"},
               {"poses_sent", "integer"},
               {"packets_sent", "integer"},
               {"packets_dropped", "integer"},
               {"setpoint_age_ns", "integer"},
               {"control_hz", "number"},
               {"vision_hz", "number"},
               {"camera_hz", "number"},
               {"mocap_hz", "number"},
               {"setpoints_hz", "number"}})},
      {"/flight", schema("fbpf.Flight", "the flight's outcome, written when its file is closed",
                         {{"t_ns", "integer"},
                          {"outcome", "string"},
                          {"reason", "string"},
                          {"duration_s", "number"},
                          {"navigations", "integer"},
                          {"goals_reached", "integer"},
                          {"failsafes_raised", "strings"},
                          {"samples_dropped", "integer"},
                          {"commands_dropped", "integer"}})},
  }};
}

}  // namespace

const std::array<FlightTopicSpec, kTopicCount>& flight_topics() {
  static const std::array<FlightTopicSpec, kTopicCount> topics = make_topics();
  return topics;
}

std::array<std::uint16_t, kTopicCount> add_flight_channels(core::log::McapWriter& w) {
  std::array<std::uint16_t, kTopicCount> channels{};
  const auto& topics = flight_topics();
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    const std::uint16_t schema =
        w.add_schema(topics[i].schema.at("title").get<std::string>(),
                     core::log::kJsonSchemaEncoding, topics[i].schema.dump());
    channels[i] = w.add_channel(schema, topics[i].topic, core::log::kJsonMessageEncoding);
  }
  return channels;
}

}  // namespace fbpf::flightlog
