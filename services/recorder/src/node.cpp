// uav_recorder: every topic to the run directory, and metrics.json at the end (from ground truth).
// It answers readiness, never a tick: it is not on the lockstep's critical path. After the
// end-of-run marker it waits until every other service of the run said done on sim/hello (each
// flushes to it first), then writes metrics.json; on SIGINT it writes what it has.
// Everything streams: each sample goes to its CSV and to run.mcap as it comes, each tick's
// ground truth (clearance, the metrics' sums) is taken once the tick is complete, so the
// recorder's memory stays flat however long the run (nothing is kept per tick).
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>
#include <uav_msgs/idl_text.hpp>

#include "recorder/metrics.hpp"
#include "uav/convert.hpp"
#include "uav/fatal.hpp"
#include "uav/mcap.hpp"
#include "uav/service.hpp"
#include "uav/walkers.hpp"
#include "uav/world.hpp"

namespace uav::recorder {

namespace {

const char* kAbout =
    "uav_recorder: records every topic of a run and computes metrics.json.\n"
    "Reads every topic reliably, keep-all (nothing lost); writes RUN_DIR/<topic>.csv,\n"
    "run.mcap, world_octomap.bt, target_path.csv, services.csv and metrics.json. Exits after\n"
    "the end-of-run marker once every other service of the run has flushed and said done.\n";

// A file the recorder cannot write: "PATH: CAUSE" (errno's text, e.g. "No space left on device").
std::runtime_error write_error(const std::string& path, const char* doing = nullptr) {
  const int e = errno;
  return std::runtime_error(path + ": " + (doing ? std::string(doing) + ": " : std::string()) +
                            (e != 0 ? std::strerror(e) : "write failed"));
}

// One CSV file per topic; rows at full double precision so two runs compare byte for byte.
// Every write is checked: a row the disk did not take throws, naming the file and the cause,
// instead of leaving a recording that silently stops. The file of a per-vehicle topic in a run of
// several vehicles (keyed) has a first column vehicle_id, so that it splits by vehicle; in a run of
// one it has not, and its bytes are those of a run before there were several.
class Csv {
 public:
  Csv(std::string path, std::string header, bool keyed = false)
      : path_(std::move(path)),
        header_(keyed ? "vehicle_id," + header : std::move(header)),
        keyed_(keyed) {}
  // enabled = false (run.csv off): the file is never made and every row is dropped.
  void open(bool enabled = true) {
    off_ = !enabled;
    if (off_) return;
    errno = 0;
    out_.open(path_);
    if (!out_) throw write_error(path_, "cannot open for writing");
    out_ << header_ << "\n";
    check();
  }
  template <typename... T>
  void row(const T&... values) {
    if (off_) return;
    errno = 0;  // so the cause read after a failed write is that write's
    bool first = true;
    ((out_ << (first ? "" : ",") << format(values), first = false), ...);
    out_ << "\n";
    check();
  }
  // A row of vehicle `vehicle_id`: the id first in a keyed file.
  template <typename... T>
  void row_of(std::uint32_t vehicle_id, const T&... values) {
    if (keyed_) {
      row(vehicle_id, values...);
    } else {
      row(values...);
    }
  }
  void flush() {
    if (off_) return;
    errno = 0;
    out_.flush();
    check();
  }
  // Flushes and closes: a file written once, at the end.
  void close() {
    if (off_) return;
    errno = 0;
    out_.close();
    check();
  }

 private:
  void check() const {
    if (!out_) throw write_error(path_);
  }
  static std::string format(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
  }
  static std::string format(bool v) { return v ? "1" : "0"; }
  template <typename I, typename = std::enable_if_t<std::is_integral_v<I>>>
  static std::string format(I v) {
    return std::to_string(v);
  }
  static std::string format(const std::string& v) {
    std::string s = "\"";
    for (char c : v) s += (c == '"') ? std::string("\"\"") : std::string(1, c);
    return s + "\"";
  }
  template <std::size_t N>
  static std::string format(const std::array<double, N>& a) {
    std::string s;
    for (std::size_t i = 0; i < N; ++i) s += (i ? "," : "") + format(a[i]);
    return s;
  }
  std::string path_, header_;
  bool keyed_ = false;
  std::ofstream out_;
  bool off_ = false;
};

// The metrics' settings of vehicle i, from the scenario: its follow point (the controller section
// with its formation offset; its distance from the person counts the lateral offset) and its
// person.
MetricsConfig metrics_config(const Scenario& s, std::size_t i) {
  MetricsConfig c;
  const TargetConfig& person = s.target_of(i);
  const ControllerConfig controller = s.controller_of(i);
  c.scenario = s.run.name;
  c.seed = person.kind == TargetKind::kPlanner ? person.seed : s.run.seed;
  // The horizontal distance of its follow point from the person: behind and to the side.
  c.follow_distance_m = std::hypot(controller.follow_distance_m, controller.lateral_offset_m);
  c.height_m = controller.height_m;
  c.settle_s = s.run.settle_s;
  c.world_has_obstacles = !s.world.empty();
  c.dt_s = s.run.dt();
  c.command_period_ticks = s.period_ticks("controller");
  return c;
}

// Every vehicle of the run, in its order, for the metrics.
std::vector<RunMetrics::Vehicle> metrics_vehicles(const Scenario& s) {
  std::vector<RunMetrics::Vehicle> out;
  for (std::size_t i = 0; i < s.vehicle_count(); ++i) {
    const VehicleSpec v = s.vehicle_spec(i);
    out.push_back({v.id, v.person, metrics_config(s, i)});
  }
  return out;
}

// A tick is complete (TickAssembler) once the vehicle/state of the tick this many later came.
constexpr std::int64_t kTickWindow = 200;

class Recorder final : public service::Service {
 public:
  explicit Recorder(const ServiceOptions& o)
      : Service("recorder", o, service::Kind::kListener, service::ReaderQos::kRecord),
        s_(scenario()),
        dir_(o.out_dir),
        clock_csv_(dir_ + "/sim_clock.csv", "tick,time_s,dt_s,lockstep,end_of_run"),
        state_csv_(dir_ + "/vehicle_state.csv",
                   "tick,time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,"
                   "p_radps,q_radps,r_radps,roll_rate_radps,pitch_rate_radps,yaw_rate_radps,"
                   "motors_cut,command_tick",
                   keyed()),
        events_csv_(dir_ + "/sim_events.csv", "tick,time_s,kind,text", keyed()),
        end_csv_(dir_ + "/sim_end.csv", "tick,time_s,reason"),
        ack_csv_(dir_ + "/sim_ack.csv", "service,tick", keyed()),
        target_csv_(dir_ + "/target_state.csv",
                    "tick,time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,yaw_rad,yaw_rate_radps,"
                    "path_length_m,finished",
                    keyed()),
        proximity_csv_(dir_ + "/sensors_proximity.csv", proximity_header(), keyed()),
        avoidance_csv_(dir_ + "/avoidance_command.csv",
                       "tick,time_s,force_x,force_y,repulsive_x,repulsive_y,vortex_x,vortex_y,"
                       "blend_weight,avoid_mode,obstacle_found,closest_distance_m,sensing_ok",
                       keyed()),
        motors_csv_(dir_ + "/control_motors.csv",
                    "tick,time_s,thrust0_n,thrust1_n,thrust2_n,thrust3_n", keyed()),
        debug_csv_(dir_ + "/control_debug.csv",
                   "tick,time_s,setpoint_x_m,setpoint_y_m,setpoint_z_m,error_x_m,error_y_m,"
                   "collective_thrust_n,roll_cmd_rad,pitch_cmd_rad,yaw_cmd_rad,torque_x_nm,"
                   "torque_y_nm,torque_z_nm,max_tilt_rad,tilt_saturated,avoidance_weight",
                   keyed()),
        status_csv_(dir_ + "/control_status.csv", "tick,time_s,stage,reason", keyed()),
        wind_csv_(dir_ + "/world_wind.csv",
                  "tick,time_s,vx_mps,vy_mps,vz_mps,mean_x_mps,"
                  "mean_y_mps,mean_z_mps"),
        imu_csv_(dir_ + "/sensors_imu.csv",
                 "tick,time_s,dt_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps", keyed()),
        fix_csv_(dir_ + "/sensors_position.csv",
                 "tick,time_s,measurement_time_s,x_m,y_m,z_m,sigma_x_m,sigma_y_m,sigma_z_m",
                 keyed()),
        altimeter_csv_(dir_ + "/sensors_altimeter.csv",
                       "tick,time_s,measurement_time_s,height_m,sigma_m", keyed()),
        estimate_csv_(dir_ + "/vehicle_estimate.csv",
                      "tick,time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,"
                      "p_radps,q_radps,r_radps,bax_mps2,bay_mps2,baz_mps2,bgx_radps,bgy_radps,"
                      "bgz_radps,sigma_x_m,sigma_y_m,sigma_z_m,sigma_vx_mps,sigma_vy_mps,"
                      "sigma_vz_mps,sigma_roll_rad,sigma_pitch_rad,sigma_yaw_rad,"
                      "fixes_accepted,fixes_rejected,fix_nis",
                      keyed()),
        detections_csv_(dir_ + "/sensors_detections.csv",
                        "tick,time_s,measurement_time_s,count,azimuth_rad,elevation_rad,range_m,"
                        "sigma_bearing_rad,sigma_range_m",
                        keyed()),
        track_csv_(dir_ + "/target_estimate.csv",
                   "tick,time_s,initialised,lost,last_detection_s,x_m,y_m,z_m,vx_mps,vy_mps,"
                   "vz_mps,yaw_rad,sigma_x_m,sigma_y_m,accepted,rejected",
                   keyed()),
        walkers_csv_(dir_ + "/world_walkers.csv",
                     "tick,time_s,walker,x_m,y_m,vx_mps,vy_mps,radius_m,height_m"),
        walkers_(walker_paths(s_.world)) {}
  ~Recorder() override { drain(); }  // a run that failed before its metrics: end the writer

 private:
  void before_open() override {
    for (Csv* c : base_csvs()) c->open(s_.run.csv);
    // The files of the topics only some runs have, in those runs.
    wind_csv_.open(s_.run.csv && s_.wind.enabled());
    imu_csv_.open(s_.run.csv && s_.sensors.imu);
    fix_csv_.open(s_.run.csv && s_.sensors.position_rate_hz > 0.0);
    altimeter_csv_.open(s_.run.csv && s_.sensors.altimeter_rate_hz > 0.0);
    estimate_csv_.open(s_.run.csv && s_.services.has("estimator"));
    detections_csv_.open(s_.run.csv && s_.services.has("detector"));
    track_csv_.open(s_.run.csv && s_.services.has("tracker"));
    walkers_csv_.open(s_.run.csv && !s_.world.walkers.empty());
    mcap_.emplace(dir_ + "/run.mcap");
    worker_ = std::thread([this] { work(); });
  }

  // The listeners only queue a copy of each sample; this thread writes the files, in arrival
  // order (so each topic's rows keep their order). In one process DDS runs a listener in the
  // writing service's thread: formatting rows there would put the recorder on the critical path.
  // A job that fails (a file the disk no longer takes) is not this thread's end: the failure is
  // kept, the jobs after it are dropped (the recording stops where the disk did), and loop()
  // ends the run with it.
  void work() {
    std::unique_lock<std::mutex> lock(queue_mutex_);
    while (true) {
      queue_cv_.wait_for(lock, kBatchWait, [this] {
        return queue_.size() >= kBatch || quit_ || (draining_ && !queue_.empty());
      });
      if (queue_.empty() && quit_) return;
      while (!queue_.empty()) {
        Job job = std::move(queue_.front());
        queue_.pop_front();
        ++busy_;
        const bool failed = !write_failure_.empty();
        lock.unlock();
        if (!failed) {
          try {
            from_ = job.from;
            job.run();
          } catch (...) {
            fail_writing(fatal::describe(std::current_exception()));
          }
        }
        lock.lock();
        --busy_;
      }
      drained_cv_.notify_all();
    }
  }
  // Called in a reader's callback: the job keeps the origin of the sample it records. The
  // writing thread is woken once a batch is queued (or by its timeout, or a drain), not for each
  // sample: in one process that wake would be a system call in the writing service's thread,
  // for every sample of every vehicle.
  void enqueue(std::function<void()> run) {
    bool wake = false;
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      if (quit_) return;  // the files are closed: a sample this late is not recorded
      queue_.push_back({std::move(run), dds::callback_origin()});
      wake = queue_.size() == kBatch;
    }
    if (wake) queue_cv_.notify_one();
  }
  // The first write failure ends the recording and, through loop(), the run.
  void fail_writing(const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      if (write_failure_.empty()) write_failure_ = why;
    }
    request_stop();
  }
  std::string write_failure() {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    return write_failure_;
  }
  // After a write failure: what was recorded goes to the files as far as the disk takes it
  // (every other file flushed, run.mcap closed), then the failure ends the recorder, exit
  // status 1, with "uav_recorder: error: DIR/FILE: CAUSE" as its last word.
  [[noreturn]] void give_up() {
    drain();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
      for (Csv* c : csvs()) {
        try {
          c->flush();
        } catch (const std::exception&) {
          // The disk is full or failing: this file keeps what it took.
        }
      }
      try {
        if (clearance_open_) clearance_csv_.flush();
      } catch (const std::exception&) {
        // As above.
      }
      try {
        if (mcap_) mcap_->close();
      } catch (const std::exception&) {
        // run.mcap then ends without its summary, at its last complete chunk; uav_mcap_info
        // reads what is there.
      }
    }
    throw std::runtime_error(write_failure());
  }
  std::vector<Csv*> csvs() {
    std::vector<Csv*> all = base_csvs();
    for (Csv* c : optional_csvs()) all.push_back(c);
    return all;
  }
  std::vector<Csv*> base_csvs() {
    return {&clock_csv_,     &state_csv_,     &events_csv_, &end_csv_,   &ack_csv_,   &target_csv_,
            &proximity_csv_, &avoidance_csv_, &motors_csv_, &debug_csv_, &status_csv_};
  }
  std::vector<Csv*> optional_csvs() {
    return {&wind_csv_,     &imu_csv_,        &fix_csv_,   &altimeter_csv_,
            &estimate_csv_, &detections_csv_, &track_csv_, &walkers_csv_};
  }
  // Waits until every queued sample is written, then ends the writing thread.
  void drain() {
    std::unique_lock<std::mutex> lock(queue_mutex_);
    draining_ = true;
    queue_cv_.notify_all();
    drained_cv_.wait(lock, [this] { return quit_ || (queue_.empty() && busy_ == 0); });
    quit_ = true;
    lock.unlock();
    queue_cv_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

  int loop() override {
    // Until the end marker, then until every other service has flushed and said done (or, for
    // one that died, left). A write failure (a full disk) stops it at once.
    while (!stopping() && !ended()) {
      wait([this] { return ended(); }, 0.5);
      try {
        flush();
      } catch (const std::exception& e) {
        fail_writing(e.what());
      }
    }
    if (!write_failure().empty()) give_up();
    const auto others_gone = [&] {
      return clock_.matched() + state_.matched() + target_.matched() + motors_.matched() +
                 debug_.matched() + proximity_.matched() + avoidance_.matched() ==
             0;
    };
    if (!stopping()) wait([&] { return all_done() || others_gone(); }, 10.0);
    if (write_failure().empty()) {
      try {
        write_metrics();
      } catch (const std::exception& e) {
        fail_writing(e.what());
      }
    }
    if (!write_failure().empty()) give_up();
    return 0;
  }

  // Whether the files of per-vehicle topics have a vehicle_id column: in a run of several.
  bool keyed() const { return s_.vehicle_count() > 1; }
  // "vehicle_id 1, 2, 3": the run's vehicles, for messages.
  std::string vehicle_ids() const {
    std::string ids;
    for (std::size_t i = 0; i < s_.vehicle_count(); ++i) {
      ids += (i ? ", " : "vehicle_id ") + std::to_string(s_.vehicle_spec(i).id);
    }
    return ids;
  }

  static std::string proximity_header() {
    std::string h = "tick,time_s,range_max_m";
    for (const char* b : {"n", "s", "e", "w", "ne", "nw", "se", "sw"}) {
      h +=
          std::string(",") + b + "_hit," + b + "_range_m," + b + "_x_m," + b + "_y_m," + b + "_z_m";
    }
    return h;
  }

  // Every 0.5 s: the CSVs to the operating system. run.mcap goes to it a chunk at a time as
  // each fills (a flush would end a chunk: tiny chunks in a slow run), so a recorder killed
  // mid-run leaves it readable up to its last complete chunk.
  void flush() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (Csv* c : csvs()) c->flush();
    if (clearance_open_) clearance_csv_.flush();
  }
  // A sample recorded, per topic and per writer incarnation (the origin of the job's sample).
  void count(const std::string& topic) {
    ++received_[topic];
    ++received_from_[from_][topic];
  }

  // Every sample also goes to run.mcap as CDR (with its encapsulation header, as DDS sent it)
  // under an omgidl schema: Foxglove and PlotJuggler open it. Log time = simulation time, so
  // the file of a lockstep run is deterministic too.
  template <typename Msg>
  void to_mcap(const Msg& m, double time_s, const std::string& topic = Topic<Msg>::kName) {
    static typename Topic<Msg>::PubSub type;
    auto it = mcap_channels_.find(topic);
    if (it == mcap_channels_.end()) {
      const std::uint16_t schema = mcap_->add_schema(type.getName(), "omgidl", msg::kIdlText);
      it = mcap_channels_
               .emplace(topic, std::make_pair(mcap_->add_channel(schema, topic, "cdr"), 0u))
               .first;
    }
    Msg copy = m;  // serialize() takes a non-const pointer
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
    if (!type.serialize(&copy, &payload)) return;
    const auto ns = static_cast<std::uint64_t>(std::llround(std::max(0.0, time_s) * 1e9));
    mcap_->write(it->second.first, it->second.second++, ns, ns, payload.data, payload.length);
  }

  void on(const msg::SimClock& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("sim/clock");
    to_mcap(m, m.time_s());
    clock_csv_.row(m.tick(), m.time_s(), m.dt_s(), m.lockstep(), m.end_of_run());
    if (m.tick() == 0 && !wall_start_) wall_start_ = std::chrono::steady_clock::now();
    last_time_s_ = m.time_s();
    if (m.end_of_run()) {
      end_tick_ = m.tick();
      wall_end_ = std::chrono::steady_clock::now();
    }
  }
  void on(const msg::VehicleState& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("vehicle/state");
    to_mcap(m, m.time_s());
    state_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.position_m(), m.velocity_mps(),
                      m.euler_rad(), m.body_rates_radps(), m.euler_rates_radps(), m.motors_cut(),
                      m.command_tick());
    if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) r->vehicle = from_msg(m);
    newest_state_tick_ = std::max(newest_state_tick_.value_or(m.tick()), m.tick());
    release_ticks();
  }
  void on(const msg::SimEvent& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("sim/events");
    to_mcap(m, m.time_s());
    events_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.kind().to_string(),
                       m.text().to_string());
    if (m.kind().to_string() == "crash") {
      if (auto c = parse_crash(m.tick(), m.time_s(), m.text().to_string(), m.vehicle_id())) {
        crashes_.push_back(*c);
      } else {
        std::cerr << "uav_recorder: warning: a crash event this recorder cannot read: "
                  << m.text().to_string() << "\n";
      }
    }
  }
  void on(const msg::SimEnd& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    count("sim/end");
    to_mcap(m, m.time_s());
    end_csv_.row(m.tick(), m.time_s(), m.reason().to_string());
    completed_ = m.reason().to_string() == "completed";
  }
  void on(const msg::LockstepAck& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    // Per ack topic: the readers let through only acks naming their topic's role, so the name
    // gives the topic.
    count(table::ack_topic(m.service().to_string()));
    // Answers of different services (and vehicles) arrive in any order: kept and written sorted
    // at the end, so two lockstep runs record the same bytes.
    acks_seen_.emplace(m.tick(), m.service().to_string(), m.vehicle_id());
  }
  void on(const msg::OctomapMsg& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("world/octomap");
    to_mcap(m, 0.0);
    map_bytes_ = m.data();
    const std::string path =
        dir_ + "/world_octomap." + (m.format().to_string() == "ot" ? "ot" : "bt");
    errno = 0;
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(m.data().data()),
            static_cast<std::streamsize>(m.data().size()));
    f.close();
    if (!f) throw write_error(path);
    // The ground truth of every tick from here on is measured against this map (it comes
    // latched before tick 0; the ticks wait for it, see release_ticks).
    clearance_ = std::make_unique<world::Clearance>(*world::from_bytes(map_bytes_));
    if (!clearance_open_) {
      clearance_csv_.open(s_.run.csv);
      clearance_open_ = true;
    }
    release_ticks();
  }
  void on(const msg::Proximity& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("sensors/proximity");
    to_mcap(m, m.time_s());
    proximity_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.range_max_m(), m.beams()[0].hit(),
                          m.beams()[0].range_m(), m.beams()[0].hit_point_m(), m.beams()[1].hit(),
                          m.beams()[1].range_m(), m.beams()[1].hit_point_m(), m.beams()[2].hit(),
                          m.beams()[2].range_m(), m.beams()[2].hit_point_m(), m.beams()[3].hit(),
                          m.beams()[3].range_m(), m.beams()[3].hit_point_m(), m.beams()[4].hit(),
                          m.beams()[4].range_m(), m.beams()[4].hit_point_m(), m.beams()[5].hit(),
                          m.beams()[5].range_m(), m.beams()[5].hit_point_m(), m.beams()[6].hit(),
                          m.beams()[6].range_m(), m.beams()[6].hit_point_m(), m.beams()[7].hit(),
                          m.beams()[7].range_m(), m.beams()[7].hit_point_m());
  }
  void on(const msg::TargetPath& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("target/path");
    to_mcap(m, 0.0);
    // The newest path of each vehicle (a replanned one replaces its first), every vehicle's in
    // the run's order (a vehicle_id the run has not: after them, by id).
    const std::uint32_t id = m.vehicle_id();
    auto& p = paths_[{metrics_.index_of(id).value_or(metrics_.size()), id}];
    p.clear();
    for (std::size_t i = 0; i < m.x_m().size() && i < m.y_m().size(); ++i) {
      p.emplace_back(m.x_m()[i], m.y_m()[i]);
    }
    Csv path(dir_ + "/target_path.csv", "x_m,y_m", keyed());
    path.open();
    for (const auto& [key, points] : paths_) {
      for (const auto& [x, y] : points) path.row_of(key.second, x, y);
    }
    path.close();
  }
  void on(const msg::TargetState& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("target/state");
    to_mcap(m, m.time_s());
    target_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.position_m(), m.velocity_mps(),
                       m.yaw_rad(), m.yaw_rate_radps(), m.path_length_m(), m.finished());
    if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) r->target = from_msg(m);
  }
  void on(const msg::AvoidanceCommand& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("avoidance/command");
    to_mcap(m, m.time_s());
    avoidance_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.force(), m.repulsive(),
                          m.vortex(), m.blend_weight(), m.avoid_mode(), m.obstacle_found(),
                          m.closest_distance_m(), m.sensing_ok());
  }
  void on(const msg::MotorCommand& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("control/motors");
    to_mcap(m, m.time_s());
    motors_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.thrust_n());
  }
  void on(const msg::ControlDebug& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("control/debug");
    to_mcap(m, m.time_s());
    debug_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.setpoint_m(), m.error_heading_m(),
                      m.collective_thrust_n(), m.roll_cmd_rad(), m.pitch_cmd_rad(), m.yaw_cmd_rad(),
                      m.torque_nm(), m.max_tilt_rad(), m.tilt_saturated(), m.avoidance_weight());
    if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) {
      r->tilt_saturated = m.tilt_saturated();
    }
  }
  void on(const msg::ControlStatus& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("control/status");
    to_mcap(m, m.time_s());
    status_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.stage().to_string(),
                       m.reason().to_string());
  }

  void on(const msg::WindState& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("world/wind");
    to_mcap(m, m.time_s());
    wind_csv_.row(m.tick(), m.time_s(), m.velocity_mps(), m.mean_mps());
  }
  void on(const msg::ImuSample& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("sensors/imu");
    to_mcap(m, m.time_s());
    imu_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.dt_s(), m.accel_mps2(), m.gyro_radps());
  }
  void on(const msg::PositionFix& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("sensors/position");
    to_mcap(m, m.time_s());
    fix_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.measurement_time_s(), m.position_m(),
                    m.sigma_m());
  }
  void on(const msg::AltimeterSample& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("sensors/altimeter");
    to_mcap(m, m.time_s());
    altimeter_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.measurement_time_s(),
                          m.height_m(), m.sigma_m());
  }
  void on(const msg::VehicleEstimate& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("vehicle/estimate");
    to_mcap(m, m.time_s());
    std::array<double, 9> sigma{};
    for (int i = 0; i < 9; ++i) sigma[i] = std::sqrt(std::max(0.0, m.covariance()[10 * i]));
    estimate_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.position_m(), m.velocity_mps(),
                         m.euler_rad(), m.body_rates_radps(), m.accel_bias_mps2(),
                         m.gyro_bias_radps(), sigma, m.fixes_accepted(), m.fixes_rejected(),
                         m.fix_nis());
    if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) {
      EstimateRecord e;
      e.vehicle = from_msg(m);
      for (int i = 0; i < 9; ++i) {
        for (int j = 0; j < 9; ++j) e.covariance(i, j) = m.covariance()[9 * i + j];
      }
      r->estimate = e;
    }
  }

  void on(const msg::TargetDetections& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("sensors/detections");
    to_mcap(m, m.time_s());
    const std::size_t n = m.detections().size();
    if (n == 0)
      detections_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.measurement_time_s(), 0, 0.0,
                             0.0, 0.0, 0.0, 0.0);
    for (const msg::Detection& d : m.detections()) {
      detections_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.measurement_time_s(), n,
                             d.azimuth_rad(), d.elevation_rad(), d.range_m(), d.sigma_bearing_rad(),
                             d.sigma_range_m());
    }
  }
  void on(const msg::TargetTrack& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("target/estimate");
    to_mcap(m, m.time_s());
    track_csv_.row_of(m.vehicle_id(), m.tick(), m.time_s(), m.initialised(), m.lost(),
                      m.last_detection_s(), m.position_m(), m.velocity_mps(), m.yaw_rad(),
                      std::sqrt(std::max(0.0, m.covariance()[0])),
                      std::sqrt(std::max(0.0, m.covariance()[5])), m.accepted(), m.rejected());
    if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) {
      TrackRecord t;
      t.initialised = m.initialised();
      t.lost = m.lost();
      t.position_m = math::Vec2(m.position_m()[0], m.position_m()[1]);
      r->track = t;
    }
  }
  void on(const msg::WalkerStates& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count("world/walkers");
    to_mcap(m, m.time_s());
    for (std::size_t i = 0; i < m.walkers().size(); ++i) {
      const msg::WalkerInfo& w = m.walkers()[i];
      walkers_csv_.row(m.tick(), m.time_s(), i, w.position_m(), w.velocity_mps(), w.radius_m(),
                       w.height_m());
    }
  }

  void write_metrics() {
    drain();
    flush();
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [tick, service, vehicle_id] : acks_seen_) {
      ack_csv_.row_of(vehicle_id, service, tick);
      msg::LockstepAck a;
      a.vehicle_id(vehicle_id);
      a.service(service);
      a.tick(tick);
      to_mcap(a, static_cast<double>(std::max<std::int64_t>(tick, 0)) * s_.run.dt(),
              table::ack_topic(service));
    }
    ack_csv_.flush();
    // The ticks still held (the last kTickWindow, or all when the map never came).
    metrics_.release_all([this](std::size_t vehicle, TickRecord& r) { complete(vehicle, r); });
    if (metrics_.late() > 0) {
      std::cerr << "uav_recorder: warning: " << metrics_.late() << " sample(s) came more than "
                << kTickWindow << " ticks after their tick and are not in metrics.json\n";
    }
    if (metrics_.unknown() > 0) {
      std::cerr << "uav_recorder: warning: " << metrics_.unknown()
                << " sample(s) named a vehicle_id that is none of the run's vehicles ("
                << vehicle_ids() << " in " << s_.file
                << "); they are in the CSV files and run.mcap, not in metrics.json\n";
    }
    if (!map_bytes_.empty()) write_ground_truth();
    const auto now = std::chrono::steady_clock::now();
    const double wall =
        wall_start_ ? std::chrono::duration<double>(wall_end_.value_or(now) - *wall_start_).count()
                    : 0.0;
    const std::int64_t steps = end_tick_.value_or(metrics_.last_tick().value_or(0));
    Metrics m = metrics_.result(steps, last_time_s_, wall, crashes_);
    m.completed = completed_;
    m.samples_received = received_;
    m.writers = writer_counts();
    for (const auto& [name, peer] : peers()) {
      if (peer.timing.steps == 0) continue;
      const double n = static_cast<double>(peer.timing.steps);
      m.service_time[name] = {1e6 * peer.timing.step_s / n, 1e6 * peer.timing.wait_s / n};
    }
    const std::string tmp = dir_ + "/metrics.json.tmp";
    errno = 0;
    std::ofstream f(tmp);
    f << to_json(m);
    f.close();
    if (!f) throw write_error(tmp);
    if (std::rename(tmp.c_str(), (dir_ + "/metrics.json").c_str()) != 0) {
      throw write_error(dir_ + "/metrics.json", "cannot rename metrics.json.tmp to it");
    }
    mcap_->close();
    closed_ = true;
    write_services();
    if (!end_tick_) std::cerr << "uav_recorder: the run did not reach its end marker\n";
  }

  // Who played each part of the run, as their hellos said (a swapped executable shows here).
  void write_services() {
    Csv out(dir_ + "/services.csv", "service,executable,done");
    out.open();
    for (const auto& [name, peer] : peers()) out.row(name, peer.executable, peer.done);
    out.close();
  }

  // Per writer incarnation (docs/ARCHITECTURE.md, metrics.json): the counts its done hello gave
  // against what came from its participant. This recorder's own writers count as reported.
  std::vector<WriterCounts> writer_counts() const {
    std::map<dds::Origin, service::Incarnation> known = incarnations();
    service::Incarnation& self = known[origin()];
    if (self.service.empty()) self.service = role();  // its own hello not seen (yet)
    if (self.executable.empty()) self.executable = "uav_recorder";
    self.done = true;
    self.written = own_counts();
    std::vector<WriterCounts> out;
    for (const auto& [from, inc] : known) {
      WriterCounts w;
      w.service = inc.service;
      w.executable = inc.executable;
      w.number = inc.number;
      w.reported = inc.done;
      w.written = inc.written;
      w.superseded = inc.superseded;
      if (auto it = received_from_.find(from); it != received_from_.end()) w.received = it->second;
      out.push_back(std::move(w));
    }
    int unannounced = 0;
    for (const auto& [from, topics] : received_from_) {
      if (known.count(from) != 0) continue;
      WriterCounts w;
      w.service = "unannounced";
      w.executable = dds::to_string(from);  // the participant, for lack of a name
      w.number = ++unannounced;
      w.received = topics;
      out.push_back(std::move(w));
    }
    return out;
  }

  // Whether a service of the run writes the map (the sensors): then the ticks wait for it. Asked
  // once the first tick is in, when every service's hello is (readiness comes before tick 0).
  bool map_expected() {
    if (!map_expected_) {
      map_expected_ = false;
      for (const auto& [name, peer] : peers()) {
        for (const service::Port& p : peer.ports) {
          if (p.writes && p.topic == "world/octomap") map_expected_ = true;
        }
      }
    }
    return *map_expected_;
  }
  // Hands on the complete ticks (kTickWindow behind the newest vehicle/state of any vehicle),
  // unless the map their clearance is measured against is still to come.
  void release_ticks() {
    if (!newest_state_tick_ || (!clearance_ && map_expected())) return;
    metrics_.release(*newest_state_tick_,
                     [this](std::size_t vehicle, TickRecord& r) { complete(vehicle, r); });
  }
  // One complete tick of vehicle `vehicle` (its index in the run): its ground-truth clearance
  // (vehicle.radius_m from the vehicle's surface to the nearest occupied voxel of the map, not
  // from the beams) to vehicle_clearance.csv, in tick order (each tick's vehicles in the run's
  // order); the metrics take it next. Nothing of it is kept.
  void complete(std::size_t vehicle, TickRecord& r) {
    if (r.vehicle && clearance_) {
      r.clearance_m = clearance_->clearance(r.vehicle->position_m, s_.vehicle.radius_m);
      clearance_csv_.row_of(s_.vehicle_spec(vehicle).id, r.tick, r.time_s, *r.clearance_m);
    }
    if (r.vehicle && !walkers_.empty()) {
      // The walkers are a function of the time: their clearance needs no sample of them.
      r.walker_clearance_m =
          *walker_clearance(walkers_, r.time_s, r.vehicle->position_m) - s_.vehicle.radius_m;
    }
  }

  // At the end: vehicle_clearance.csv closed, and the map's footprint.
  void write_ground_truth() {
    const std::unique_ptr<octomap::OcTree> map = world::from_bytes(map_bytes_);
    // Occupied leaves projected to the plane, one row per cell, for the 2D figures.
    std::set<std::tuple<double, double, double>> cells;
    for (auto it = map->begin_leafs(), end = map->end_leafs(); it != end; ++it) {
      if (map->isNodeOccupied(*it)) cells.emplace(it.getX(), it.getY(), it.getSize());
    }
    Csv footprint(dir_ + "/world_footprint.csv", "x_m,y_m,size_m");
    footprint.open(s_.run.csv);
    for (const auto& [x, y, size] : cells) footprint.row(x, y, size);
    clearance_csv_.close();
    clearance_open_ = false;
    footprint.close();
  }

  const Scenario& s_;
  std::string dir_;
  std::vector<std::uint8_t> map_bytes_;
  std::mutex mutex_;
  // Per vehicle and tick, only the ticks not yet complete (about kTickWindow per vehicle); the
  // ground truth of those handed on goes to the accumulators and vehicle_clearance.csv.
  RunMetrics metrics_{metrics_vehicles(s_), s_.vehicle.radius_m, kTickWindow};
  std::optional<std::int64_t> newest_state_tick_;
  std::unique_ptr<world::Clearance> clearance_;  // of the newest map
  std::optional<bool> map_expected_;
  Csv clearance_csv_{dir_ + "/vehicle_clearance.csv", "tick,time_s,clearance_m", keyed()};
  // The newest target/path of each vehicle, by (index in the run, vehicle_id).
  std::map<std::pair<std::size_t, std::uint32_t>, std::vector<std::pair<double, double>>> paths_;
  bool clearance_open_ = false;
  std::map<std::string, std::uint64_t> received_;
  std::map<dds::Origin, std::map<std::string, std::uint64_t>> received_from_;  // per writer
  dds::Origin from_{};  // the origin of the sample being recorded (the writing thread's)
  std::set<std::tuple<std::int64_t, std::string, std::uint32_t>> acks_seen_;  // tick, role, vehicle
  std::optional<std::int64_t> end_tick_;
  std::vector<Crash> crashes_;  // from sim/events, in order
  bool completed_ = false;      // sim/end said "completed"
  bool closed_ = false;         // metrics.json written: the files take no more rows
  double last_time_s_ = 0.0;
  std::optional<std::chrono::steady_clock::time_point> wall_start_, wall_end_;
  Csv clock_csv_, state_csv_, events_csv_, end_csv_, ack_csv_, target_csv_, proximity_csv_,
      avoidance_csv_, motors_csv_, debug_csv_, status_csv_, wind_csv_, imu_csv_, fix_csv_,
      altimeter_csv_, estimate_csv_, detections_csv_, track_csv_, walkers_csv_;
  std::vector<WalkerPath> walkers_;
  std::optional<mcap::Writer> mcap_;
  std::map<std::string, std::pair<std::uint16_t, std::uint32_t>> mcap_channels_;  // id, sequence
  template <typename Msg>
  service::Input<Msg>& record() {
    return input<Msg>([this](const Msg& m) { enqueue([this, m] { on(m); }); });
  }
  struct Job {
    std::function<void()> run;
    dds::Origin from;  // the writer of the sample it records
  };
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_, drained_cv_;
  std::deque<Job> queue_;
  std::string write_failure_;  // the first file that could not be written, and why
  int busy_ = 0;
  bool quit_ = false;
  bool draining_ = false;  // drain() waits: the writing thread empties the queue at once
  // The writing thread's batch: it is woken when this many samples are queued, else after
  // kBatchWait (the files lag the run by at most that).
  static constexpr std::size_t kBatch = 256;
  static constexpr std::chrono::milliseconds kBatchWait{20};
  std::thread worker_;
  service::Input<msg::SimClock>& clock_ = record<msg::SimClock>();
  service::Input<msg::VehicleState>& state_ = record<msg::VehicleState>();
  service::Input<msg::SimEvent>& events_ = record<msg::SimEvent>();
  service::Input<msg::SimEnd>& end_ = record<msg::SimEnd>();
  service::AckInputs& acks_ =
      acks([this](const msg::LockstepAck& m) { enqueue([this, m] { on(m); }); });
  service::Input<msg::OctomapMsg>& octomap_ = record<msg::OctomapMsg>();
  service::Input<msg::Proximity>& proximity_ = record<msg::Proximity>();
  service::Input<msg::TargetPath>& path_ = record<msg::TargetPath>();
  service::Input<msg::TargetState>& target_ = record<msg::TargetState>();
  service::Input<msg::AvoidanceCommand>& avoidance_ = record<msg::AvoidanceCommand>();
  service::Input<msg::MotorCommand>& motors_ = record<msg::MotorCommand>();
  service::Input<msg::ControlDebug>& debug_ = record<msg::ControlDebug>();
  service::Input<msg::ControlStatus>& status_ = record<msg::ControlStatus>();
  service::Input<msg::WindState>& wind_ = record<msg::WindState>();
  service::Input<msg::ImuSample>& imu_ = record<msg::ImuSample>();
  service::Input<msg::PositionFix>& fix_ = record<msg::PositionFix>();
  service::Input<msg::AltimeterSample>& altimeter_ = record<msg::AltimeterSample>();
  service::Input<msg::VehicleEstimate>& estimate_ = record<msg::VehicleEstimate>();
  service::Input<msg::TargetDetections>& detections_ = record<msg::TargetDetections>();
  service::Input<msg::TargetTrack>& track_ = record<msg::TargetTrack>();
  service::Input<msg::WalkerStates>& walkers_in_ = record<msg::WalkerStates>();
};

}  // namespace
}  // namespace uav::recorder

namespace uav::recorder {
service::Factory factory() { return service::factory_of<Recorder>("uav_recorder", kAbout); }
}  // namespace uav::recorder
