// uav_recorder: every topic to the run directory, and metrics.json at the end (from ground truth).
// It answers readiness, never a tick: it is not on the lockstep's critical path. After the
// end-of-run marker it waits until every other service of the run said done on sim/hello (each
// flushes to it first), then writes metrics.json; on SIGINT it writes what it has.
// Everything streams: each sample goes to its CSV and to run.mcap as it comes, each tick's
// ground truth (clearance, the metrics' sums) is taken once the tick is complete, so the
// recorder's memory stays flat however long the run (nothing is kept per tick).
// What it records of each topic is one row of kRecorded (its CSV's columns and rows); one handler
// records a sample of any topic, and take() adds what some topics are besides (the metrics' ground
// truth, the map, the path).
#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>
#include <type_traits>
#include <uav_msgs/idl_text.hpp>

#include "recorder/csv_file.hpp"
#include "recorder/ground_truth.hpp"
#include "recorder/metrics.hpp"
#include "uav/convert.hpp"
#include "uav/fatal.hpp"
#include "uav/mcap.hpp"
#include "uav/params.hpp"
#include "uav/service.hpp"
#include "uav/walkers.hpp"
#include "uav/world.hpp"

namespace uav::recorder {

namespace {

const char* kAbout =
    "uav_recorder: records every topic of a run and computes metrics.json.\n"
    "Reads every topic reliably, keep-all (nothing lost); writes RUN_DIR/<topic>.csv,\n"
    "run.mcap, world_octomap.bt, target_path.csv, services.csv and metrics.json. Exits after\n"
    "the end-of-run marker once every other service of the run has flushed and said done.\n"
    "RUN_DIR/progress: the run's progress from sim/clock, for deploy/run.sh.\n";

// ---- The recorded topics ------------------------------------------------------------------------

// How the recorder records one topic (its name and type are Topic<Msg>'s, uav/topics.hpp). Its
// CSV is RUN_DIR/<the name, '/' as '_'>.csv; in a run of several vehicles that of a per-vehicle
// topic (table::per_vehicle) has a first column vehicle_id. Every sample goes to run.mcap too.
template <typename Msg>
struct Recorded {
  std::string columns;              // the CSV's header; empty: no CSV of the samples
  bool (*in_run)(const Scenario&);  // whether the run has the topic, so its CSV; nullptr: every run
  void (*rows)(Csv&, const Msg&);   // the CSV rows of a sample; nullptr: none as it comes
  // Recorded at the end, sorted, rather than as each sample comes: the acks, which the services
  // send in any order (sorted, two lockstep runs record the same bytes).
  bool sorted_at_end = false;
};

std::string proximity_columns() {
  std::string h = "tick,time_s,range_max_m";
  for (const char* b : {"n", "s", "e", "w", "ne", "nw", "se", "sw"}) {
    h += std::string(",") + b + "_hit," + b + "_range_m," + b + "_x_m," + b + "_y_m," + b + "_z_m";
  }
  return h;
}

// Every topic the recorder reads. What some of them are besides a record (the metrics' ground
// truth, the map, the path) is Recorder::take().
const auto kRecorded = std::make_tuple(  // in the order of the ports (--help)
    Recorded<msg::SimClock>{"tick,time_s,dt_s,lockstep,end_of_run", nullptr,
                            [](Csv& c, const msg::SimClock& m) {
                              c.sample(m, m.dt_s(), m.lockstep(), m.end_of_run());
                            }},
    Recorded<msg::VehicleState>{
        "tick,time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,p_radps,q_radps,"
        "r_radps,roll_rate_radps,pitch_rate_radps,yaw_rate_radps,motors_cut,command_tick",
        nullptr,
        [](Csv& c, const msg::VehicleState& m) {
          c.sample(m, m.position_m(), m.velocity_mps(), m.euler_rad(), m.body_rates_radps(),
                   m.euler_rates_radps(), m.motors_cut(), m.command_tick());
        }},
    // A contact's fields after the text (empty hit and defaults for the other kinds).
    Recorded<msg::SimEvent>{"tick,time_s,kind,text,hit,hit_index,speed_mps,clearance_m,x_m,y_m,z_m",
                            nullptr,
                            [](Csv& c, const msg::SimEvent& m) {
                              c.sample(m, m.kind().to_string(), m.text().to_string(),
                                       m.hit().to_string(), m.hit_index(), m.speed_mps(),
                                       m.clearance_m(), m.position_m());
                            }},
    Recorded<msg::SimEnd>{
        "tick,time_s,reason", nullptr,
        [](Csv& c, const msg::SimEnd& m) { c.sample(m, m.reason().to_string()); }},
    // Every ack topic (sim/ack/ROLE) to one file, written at the end.
    Recorded<msg::LockstepAck>{"service,tick", nullptr, nullptr, true},
    // The map goes to a file of its own, world_octomap.bt (take()).
    Recorded<msg::OctomapMsg>{"", nullptr, nullptr},
    Recorded<msg::Proximity>{proximity_columns(), nullptr,
                             [](Csv& c, const msg::Proximity& m) {
                               // Per beam, in the order of the columns: hit, range, hit point.
                               std::array<std::tuple<bool, double, std::array<double, 3>>, 8> b;
                               for (std::size_t i = 0; i < b.size(); ++i) {
                                 const msg::Beam& beam = m.beams()[i];
                                 b[i] = std::make_tuple(beam.hit(), beam.range_m(),
                                                        beam.hit_point_m());
                               }
                               c.sample(m, m.range_max_m(), b);
                             }},
    // The newest path of each vehicle goes to target_path.csv, rewritten (take()).
    Recorded<msg::TargetPath>{"", nullptr, nullptr},
    Recorded<msg::TargetState>{
        "tick,time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,yaw_rad,yaw_rate_radps,path_length_m,"
        "finished",
        nullptr,
        [](Csv& c, const msg::TargetState& m) {
          c.sample(m, m.position_m(), m.velocity_mps(), m.yaw_rad(), m.yaw_rate_radps(),
                   m.path_length_m(), m.finished());
        }},
    Recorded<msg::AvoidanceCommand>{
        "tick,time_s,force_x,force_y,repulsive_x,repulsive_y,vortex_x,vortex_y,blend_weight,"
        "avoid_mode,obstacle_found,closest_distance_m,sensing_ok",
        nullptr,
        [](Csv& c, const msg::AvoidanceCommand& m) {
          c.sample(m, m.force(), m.repulsive(), m.vortex(), m.blend_weight(), m.avoid_mode(),
                   m.obstacle_found(), m.closest_distance_m(), m.sensing_ok());
        }},
    Recorded<msg::MotorCommand>{
        "tick,time_s,thrust0_n,thrust1_n,thrust2_n,thrust3_n", nullptr,
        [](Csv& c, const msg::MotorCommand& m) { c.sample(m, m.thrust_n()); }},
    Recorded<msg::ControlDebug>{
        "tick,time_s,setpoint_x_m,setpoint_y_m,setpoint_z_m,error_x_m,error_y_m,"
        "collective_thrust_n,roll_cmd_rad,pitch_cmd_rad,yaw_cmd_rad,torque_x_nm,torque_y_nm,"
        "torque_z_nm,max_tilt_rad,tilt_saturated,avoidance_weight",
        nullptr,
        [](Csv& c, const msg::ControlDebug& m) {
          c.sample(m, m.setpoint_m(), m.error_heading_m(), m.collective_thrust_n(),
                   m.roll_cmd_rad(), m.pitch_cmd_rad(), m.yaw_cmd_rad(), m.torque_nm(),
                   m.max_tilt_rad(), m.tilt_saturated(), m.avoidance_weight());
        }},
    Recorded<msg::ControlStatus>{"tick,time_s,stage,reason", nullptr,
                                 [](Csv& c, const msg::ControlStatus& m) {
                                   c.sample(m, m.stage().to_string(), m.reason().to_string());
                                 }},
    // The topics only some runs have: their files in those runs.
    Recorded<msg::WindState>{
        "tick,time_s,vx_mps,vy_mps,vz_mps,mean_x_mps,mean_y_mps,mean_z_mps",
        [](const Scenario& s) { return s.wind.enabled(); },
        [](Csv& c, const msg::WindState& m) { c.sample(m, m.velocity_mps(), m.mean_mps()); }},
    Recorded<msg::ImuSample>{
        "tick,time_s,dt_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps",
        [](const Scenario& s) { return s.sensors.imu; },
        [](Csv& c, const msg::ImuSample& m) {
          c.sample(m, m.dt_s(), m.accel_mps2(), m.gyro_radps());
        }},
    Recorded<msg::PositionFix>{
        "tick,time_s,measurement_time_s,x_m,y_m,z_m,sigma_x_m,sigma_y_m,sigma_z_m",
        [](const Scenario& s) { return s.sensors.position_rate_hz > 0.0; },
        [](Csv& c, const msg::PositionFix& m) {
          c.sample(m, m.measurement_time_s(), m.position_m(), m.sigma_m());
        }},
    Recorded<msg::AltimeterSample>{
        "tick,time_s,measurement_time_s,height_m,sigma_m",
        [](const Scenario& s) { return s.sensors.altimeter_rate_hz > 0.0; },
        [](Csv& c, const msg::AltimeterSample& m) {
          c.sample(m, m.measurement_time_s(), m.height_m(), m.sigma_m());
        }},
    Recorded<msg::VehicleEstimate>{
        "tick,time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,p_radps,q_radps,"
        "r_radps,bax_mps2,bay_mps2,baz_mps2,bgx_radps,bgy_radps,bgz_radps,sigma_x_m,sigma_y_m,"
        "sigma_z_m,sigma_vx_mps,sigma_vy_mps,sigma_vz_mps,sigma_roll_rad,sigma_pitch_rad,"
        "sigma_yaw_rad,fixes_accepted,fixes_rejected,fix_nis",
        [](const Scenario& s) { return s.services.has("estimator"); },
        [](Csv& c, const msg::VehicleEstimate& m) {
          // The standard deviations: the diagonal of the 9 x 9 covariance.
          std::array<double, 9> sigma{};
          for (int i = 0; i < 9; ++i) sigma[i] = std::sqrt(std::max(0.0, m.covariance()[10 * i]));
          c.sample(m, m.position_m(), m.velocity_mps(), m.euler_rad(), m.body_rates_radps(),
                   m.accel_bias_mps2(), m.gyro_bias_radps(), sigma, m.fixes_accepted(),
                   m.fixes_rejected(), m.fix_nis());
        }},
    Recorded<msg::TargetDetections>{
        "tick,time_s,measurement_time_s,count,azimuth_rad,elevation_rad,range_m,"
        "sigma_bearing_rad,sigma_range_m",
        [](const Scenario& s) { return s.services.has("detector"); },
        [](Csv& c, const msg::TargetDetections& m) {
          // A row per detection; a sample with none is a row of zeros, so that every tick shows.
          const std::size_t n = m.detections().size();
          if (n == 0) c.sample(m, m.measurement_time_s(), 0, 0.0, 0.0, 0.0, 0.0, 0.0);
          for (const msg::Detection& d : m.detections()) {
            c.sample(m, m.measurement_time_s(), n, d.azimuth_rad(), d.elevation_rad(),
                     d.range_m(), d.sigma_bearing_rad(), d.sigma_range_m());
          }
        }},
    Recorded<msg::TargetTrack>{
        "tick,time_s,initialised,lost,last_detection_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,yaw_rad,"
        "sigma_x_m,sigma_y_m,accepted,rejected",
        [](const Scenario& s) { return s.services.has("tracker"); },
        [](Csv& c, const msg::TargetTrack& m) {
          c.sample(m, m.initialised(), m.lost(), m.last_detection_s(), m.position_m(),
                   m.velocity_mps(), m.yaw_rad(), std::sqrt(std::max(0.0, m.covariance()[0])),
                   std::sqrt(std::max(0.0, m.covariance()[5])), m.accepted(), m.rejected());
        }},
    Recorded<msg::WalkerStates>{
        "tick,time_s,walker,x_m,y_m,vx_mps,vy_mps,radius_m,height_m",
        // A world role other than uav_world may bring walkers the scenario does not have.
        [](const Scenario& s) {
          return !s.world.walkers.empty() ||
                 (s.services.has("world") && s.services.executables.at("world") != "uav_world");
        },
        [](Csv& c, const msg::WalkerStates& m) {
          for (std::size_t i = 0; i < m.walkers().size(); ++i) {
            const msg::WalkerInfo& w = m.walkers()[i];
            c.sample(m, i, w.position_m(), w.velocity_mps(), w.radius_m(), w.height_m());
          }
        }});

// A recorded topic in a run: its row of kRecorded, its CSV (if it has one) and its reader (the
// acks: one per ack topic).
template <typename Msg>
struct Channel {
  using Reader = std::conditional_t<std::is_same_v<Msg, msg::LockstepAck>, service::AckInputs,
                                    service::Input<Msg>>;
  Channel(const Recorded<Msg>& how, const std::string& dir, bool keyed) : how(how) {
    std::string file = Topic<Msg>::kName;
    std::replace(file.begin(), file.end(), '/', '_');
    if (!how.columns.empty()) {
      csv.emplace(dir + "/" + file + ".csv", how.columns,
                  keyed && table::per_vehicle(Topic<Msg>::kName));
    }
  }
  const Recorded<Msg>& how;
  std::optional<Csv> csv;
  Reader* reader = nullptr;
};
template <typename... Msg>
std::tuple<Channel<Msg>...> channels_of(const std::tuple<Recorded<Msg>...>&);

// Whether Msg has a simulation time (the latched map and path have none).
template <typename Msg, typename = void>
struct HasTime : std::false_type {};
template <typename Msg>
struct HasTime<Msg, std::void_t<decltype(std::declval<const Msg&>().time_s())>> : std::true_type {};

class Recorder final : public service::Service {
 public:
  explicit Recorder(const ServiceOptions& o)
      : Service("recorder", o, service::Kind::kListener, service::ReaderQos::kRecord),
        s_(scenario()),
        dir_(o.out_dir),
        run_id_(o.run_id),
        channels_(std::apply(
            [this](const auto&... how) { return Channels(Channel(how, dir_, keyed())...); },
            kRecorded)) {
    each_channel([this](auto& c) { listen(c); });
  }
  ~Recorder() override { drain(); }  // a run that failed before its metrics: end the writer

 private:
  void before_open() override {
    each_channel([this](auto& c) {
      if (c.csv) c.csv->open(s_.run.csv && (!c.how.in_run || c.how.in_run(s_)));
    });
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
      truth_.flush_quietly();
      try {
        if (mcap_) mcap_->close();
      } catch (const std::exception&) {
        // run.mcap then ends without its summary, at its last complete chunk; uav_mcap_info
        // reads what is there.
      }
    }
    throw std::runtime_error(write_failure());
  }
  // The CSV of every topic that has one.
  std::vector<Csv*> csvs() {
    std::vector<Csv*> all;
    each_channel([&](auto& c) {
      if (c.csv) all.push_back(&*c.csv);
    });
    return all;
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
      return matched<msg::SimClock, msg::VehicleState, msg::TargetState, msg::MotorCommand,
                     msg::ControlDebug, msg::Proximity, msg::AvoidanceCommand>() == 0;
    };
    // In lockstep the others wait for this recorder to have every sample before they say done
    // (Service::finish): as long as they do, so does it.
    const double limit_s =
        s_.run.mode == TimeMode::kLockstep ? Service::kLockstepFlushS + 10.0 : 10.0;
    if (!stopping()) wait([&] { return all_done() || others_gone(); }, limit_s);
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

  // Every 0.5 s: the CSVs to the operating system, whole rows. run.mcap goes to it a chunk at a
  // time as each fills, and in realtime at least every kChunkWallS of wall time (a flush ends a
  // chunk; a realtime chunk of one vehicle takes more than 8 s to fill), so a recorder killed
  // mid-run leaves it readable up to its last complete chunk: in realtime, all but the last
  // second. A lockstep run, fast, fills its chunks first.
  void flush() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (Csv* c : csvs()) c->flush();
    truth_.flush();
    const auto now = std::chrono::steady_clock::now();
    if (s_.run.mode == TimeMode::kRealtime && mcap_ &&
        now - last_chunk_ >= std::chrono::duration<double>(kChunkWallS)) {
      mcap_->flush();
      last_chunk_ = now;
    }
  }
  static constexpr double kChunkWallS = 1.0;
  static constexpr double kAckChunkS = 5.0;  // log time spanned by one chunk of the sorted acks
  std::chrono::steady_clock::time_point last_chunk_ = std::chrono::steady_clock::now();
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

  // Every recorded topic's channel, in kRecorded's order.
  template <typename F>
  void each_channel(F f) {
    std::apply([&](auto&... c) { (f(c), ...); }, channels_);
  }
  template <typename Msg>
  Channel<Msg>& channel() {
    return std::get<Channel<Msg>>(channels_);
  }
  // The writers the readers of these topics have matched, in all.
  template <typename... Msg>
  int matched() {
    return (channel<Msg>().reader->matched() + ...);
  }
  // The topic's reader (the acks: one per ack topic): each sample to the writing thread.
  template <typename Msg>
  void listen(Channel<Msg>& c) {
    const auto each = [this, &c](const Msg& m) { enqueue([this, &c, m] { on(c, m); }); };
    if constexpr (std::is_same_v<Msg, msg::LockstepAck>) {
      c.reader = &acks(each);
    } else {
      c.reader = &input<Msg>(each);
    }
  }

  // A sample of any topic: counted, to run.mcap and its CSV, then what it is besides.
  template <typename Msg>
  void on(Channel<Msg>& c, const Msg& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;  // late samples (a stopped run) after metrics.json is written
    count(topic_of(m));
    if (!c.how.sorted_at_end) {
      if constexpr (HasTime<Msg>::value) {
        to_mcap(m, m.time_s());
      } else {
        to_mcap(m, 0.0);
      }
    }
    if (c.how.rows) c.how.rows(*c.csv, m);
    take(m);
  }
  template <typename Msg>
  static std::string topic_of(const Msg&) {
    return Topic<Msg>::kName;
  }
  // Per ack topic: the readers let through only acks naming their topic's role, so the name
  // gives the topic.
  static std::string topic_of(const msg::LockstepAck& m) {
    return table::ack_topic(m.service().to_string());
  }

  // What a sample is besides its record; most are only that.
  template <typename Msg>
  void take(const Msg&) {}
  void take(const msg::SimClock& m) {
    if (m.tick() == 0 && !wall_start_) {
      wall_start_ = std::chrono::steady_clock::now();
      wall_clock_start_ = std::chrono::system_clock::now();
    }
    truth_.take(m);
    if (m.end_of_run()) wall_end_ = std::chrono::steady_clock::now();
    write_progress(m);
  }
  // RUN_DIR/progress, the line deploy/run.sh shows: "sim T s of D s, tick K/N, real-time factor
  // R", from sim/clock as recorded (so whatever program plays dynamics, the run's clock gives it),
  // at most four times a second and at the end marker. Replaced whole (written aside, renamed),
  // so a reader never sees half a line; for people and run.sh's polling only, so a write that
  // fails is no failure of the recording.
  void write_progress(const msg::SimClock& m) {
    const auto now = std::chrono::steady_clock::now();
    if (!m.end_of_run() && last_progress_ && now - *last_progress_ < std::chrono::milliseconds(250))
      return;
    last_progress_ = now;
    const double wall =
        wall_start_ ? std::chrono::duration<double>(now - *wall_start_).count() : 0.0;
    const std::string path = dir_ + "/progress";
    std::ofstream f(path + ".tmp");
    f << "sim " << m.time_s() << " s of " << s_.run.duration_s << " s, tick " << m.tick() << "/"
      << s_.run.ticks() << ", real-time factor " << (wall > 0 ? m.time_s() / wall : 0.0) << "\n";
    f.close();
    if (f) std::rename((path + ".tmp").c_str(), path.c_str());
  }
  // The metrics topics and the run's end: the ground truth's.
  void take(const msg::VehicleState& m) { truth_.take(m); }
  void take(const msg::SimEvent& m) { truth_.take(m); }
  void take(const msg::SimEnd& m) { truth_.take(m); }
  void take(const msg::WalkerStates& m) { truth_.take(m); }
  void take(const msg::TargetState& m) { truth_.take(m); }
  void take(const msg::ControlDebug& m) { truth_.take(m); }
  void take(const msg::VehicleEstimate& m) { truth_.take(m); }
  void take(const msg::TargetTrack& m) { truth_.take(m); }
  void take(const msg::LockstepAck& m) {
    // Answers of different services (and vehicles) arrive in any order: kept and written sorted
    // at the end, so two lockstep runs record the same bytes.
    acks_seen_.emplace(m.tick(), m.service().to_string(), m.vehicle_id());
  }
  void take(const msg::OctomapMsg& m) {
    const std::string path =
        dir_ + "/world_octomap." + (m.format().to_string() == "ot" ? "ot" : "bt");
    errno = 0;
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(m.data().data()),
            static_cast<std::streamsize>(m.data().size()));
    f.close();
    if (!f) throw write_error(path);
    truth_.take(m);
  }
  void take(const msg::TargetPath& m) {
    // The newest path of each vehicle (a replanned one replaces its first), every vehicle's in
    // the run's order (a vehicle_id the run has not: after them, by id).
    const std::uint32_t id = m.vehicle_id();
    auto& p = paths_[{truth_.index_of(id).value_or(truth_.vehicles()), id}];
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

  void write_metrics() {
    drain();
    flush();
    std::lock_guard<std::mutex> lock(mutex_);
    // The acks, sorted, in chunks of their own, each of at most kAckChunkS of log time: the
    // run's last chunk then spans the last samples' times, not the whole run from the readiness
    // acks at log time 0, and no ack chunk spans the run either (a seek into such a chunk would
    // decompress it whatever the time sought).
    double ack_chunk_until = -1.0;
    for (const auto& [tick, service, vehicle_id] : acks_seen_) {
      channel<msg::LockstepAck>().csv->row_of(vehicle_id, service, tick);
      msg::LockstepAck a;
      a.vehicle_id(vehicle_id);
      a.service(service);
      a.tick(tick);
      const double t = static_cast<double>(std::max<std::int64_t>(tick, 0)) * s_.run.dt();
      if (mcap_ && t >= ack_chunk_until) {
        mcap_->flush();
        ack_chunk_until = (std::floor(t / kAckChunkS) + 1.0) * kAckChunkS;
      }
      to_mcap(a, t, table::ack_topic(service));
    }
    channel<msg::LockstepAck>().csv->flush();
    const auto now = std::chrono::steady_clock::now();
    const double wall =
        wall_start_ ? std::chrono::duration<double>(wall_end_.value_or(now) - *wall_start_).count()
                    : 0.0;
    Metrics m = truth_.finish(wall);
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
    write_mcap_metadata(m);
    mcap_->close();
    closed_ = true;
    write_services();
    if (!truth_.end_tick()) std::cerr << "uav_recorder: the run did not reach its end marker\n";
  }

  // run.mcap's Metadata and Attachment records, at the end (docs/ARCHITECTURE.md, "run.mcap"):
  // "run" (scenario, seed, run id, mode, the time base of the log times, the wall clock at tick
  // 0), "metrics" (the verdict and the headline figures of metrics.json), and the scenario file
  // flown as the attachment scenario.yaml.
  void write_mcap_metadata(const Metrics& m) {
    std::map<std::string, std::string> run = {
        {"scenario", s_.run.name},
        {"seed", std::to_string(m.seed)},
        {"run_id", run_id_},
        {"mode", s_.run.mode == TimeMode::kLockstep ? "lockstep" : "realtime"},
        {"vehicles", std::to_string(s_.vehicle_count())},
        {"duration_s", format_number(s_.run.duration_s)},
        {"rate_hz", format_number(s_.run.rate_hz)},
        {"time_base",
         "simulation: log time = publish time = simulated time of the sample (tick x dt), from "
         "0 at tick 0; wall_clock_at_tick0_utc is the wall clock then"},
        {"wall_clock_at_tick0_utc", wall_clock_start_ ? utc(*wall_clock_start_) : "unknown"},
    };
    mcap_->write_metadata("run", run);
    mcap_->write_metadata("metrics", headline(m));
    std::ifstream in(s_.file, std::ios::binary);
    const std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in || in.eof()) {
      mcap_->write_attachment("scenario.yaml", "application/yaml", 0, 0,
                              reinterpret_cast<const std::uint8_t*>(yaml.data()), yaml.size());
    }
  }
  // "2026-12-21T19:53:58.123456789Z".
  static std::string utc(std::chrono::system_clock::time_point t) {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch());
    const std::time_t secs = static_cast<std::time_t>(ns.count() / 1000000000);
    std::tm tm{};
    gmtime_r(&secs, &tm);
    char buf[64];
    const std::size_t n = std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
    std::snprintf(buf + n, sizeof buf - n, ".%09lldZ",
                  static_cast<long long>(ns.count() % 1000000000));
    return buf;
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

  // The topics the run's services write, as their hellos say (the ground truth's lockstep waits
  // for the metrics topics written, and for the map when a service writes it).
  std::vector<std::string> written_topics() {
    std::vector<std::string> out;
    for (const auto& [name, peer] : peers()) {
      for (const service::Port& p : peer.ports) {
        if (p.writes) out.push_back(p.topic);
      }
    }
    return out;
  }

  const Scenario& s_;
  std::string dir_;
  std::string run_id_;
  std::mutex mutex_;
  GroundTruth truth_{s_, dir_, [this] { return written_topics(); }, "uav_recorder"};
  // The newest target/path of each vehicle, by (index in the run, vehicle_id).
  std::map<std::pair<std::size_t, std::uint32_t>, std::vector<std::pair<double, double>>> paths_;
  std::map<std::string, std::uint64_t> received_;
  std::map<dds::Origin, std::map<std::string, std::uint64_t>> received_from_;  // per writer
  dds::Origin from_{};  // the origin of the sample being recorded (the writing thread's)
  std::set<std::tuple<std::int64_t, std::string, std::uint32_t>> acks_seen_;  // tick, role, vehicle
  bool closed_ = false;  // metrics.json written: the files take no more rows
  std::optional<std::chrono::steady_clock::time_point> wall_start_, wall_end_;
  std::optional<std::chrono::system_clock::time_point> wall_clock_start_;  // tick 0's, for metadata
  std::optional<std::chrono::steady_clock::time_point> last_progress_;     // of RUN_DIR/progress
  using Channels = decltype(channels_of(kRecorded));
  Channels channels_;
  std::optional<mcap::Writer> mcap_;
  std::map<std::string, std::pair<std::uint16_t, std::uint32_t>> mcap_channels_;  // id, sequence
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
};

}  // namespace
}  // namespace uav::recorder

namespace uav::recorder {
service::Factory factory() { return service::factory_of<Recorder>("uav_recorder", kAbout); }
}  // namespace uav::recorder
