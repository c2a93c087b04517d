//! DDS endpoints of the G1's low-level interface over dust_dds: the controller's side (reads
//! `rt/lowstate` and the localization, writes `rt/lowcmd`) and the robot's side (the reverse),
//! for a real G1 or the simulated one.
//!
//! QoS are the DDS defaults the Unitree SDK's channels use: reliable writers, best-effort
//! keep-last-1 readers, volatile durability. The transport is RTPS over UDP on one network
//! interface ([`DdsConfig::interface`]; the G1's wired network is usually `eth0`, tests use `lo`).
//! Type information is not announced, so CycloneDDS matches the topics by type name (as it does
//! for the SDK's IDL types): dust_dds' type objects hash differently from CycloneDDS' for the
//! same IDL, and CycloneDDS then never resolves them.

use crate::msg::{
    LOCALIZATION_TOPIC, LOCALIZATION_TYPE, LOW_CMD_TOPIC, LOW_CMD_TYPE, LOW_STATE_TOPIC, LOW_STATE_TYPE,
    LocalizationMsg, LowCmd, LowState,
};
use dust_dds::configuration::DustDdsConfigurationBuilder;
use dust_dds::domain::domain_participant::DomainParticipant;
use dust_dds::domain::domain_participant_factory::DomainParticipantFactory;
use dust_dds::infrastructure::listener::NO_LISTENER;
use dust_dds::infrastructure::qos::QosKind;
use dust_dds::infrastructure::sample_info::{ANY_INSTANCE_STATE, ANY_SAMPLE_STATE, ANY_VIEW_STATE};
use dust_dds::infrastructure::status::NO_STATUS;
use dust_dds::publication::data_writer::DataWriter;
use dust_dds::subscription::data_reader::DataReader;
use dust_dds::xtypes::type_support::TypeSupport;
use std::time::{Duration, Instant};

/// Where the endpoints talk.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct DdsConfig {
    /// DDS domain (the Unitree SDK uses 0, the default).
    pub domain_id: i32,
    /// Network interface name (`eth0`, `lo`, …); `None` (the default) for every interface.
    pub interface: Option<String>,
}

/// A DDS failure, naming the operation.
#[derive(Debug, thiserror::Error)]
#[error("DDS: {what}: {message}")]
pub struct DdsFailure {
    /// What was being done.
    pub what: String,
    /// dust_dds' error.
    pub message: String,
}

fn failed<E: std::fmt::Debug>(what: impl Into<String>) -> impl FnOnce(E) -> DdsFailure {
    let what = what.into();
    move |e| DdsFailure { what, message: format!("{e:?}") }
}

/// A domain participant that leaves the domain when dropped.
struct Participant(DomainParticipant);

impl Participant {
    fn join(cfg: &DdsConfig) -> Result<Self, DdsFailure> {
        let factory = DomainParticipantFactory::get_instance();
        factory.get_mut_transport().set_interface_name(cfg.interface.clone());
        let configuration = DustDdsConfigurationBuilder::new()
            .enable_type_information(false)
            .build()
            .map_err(failed("configuring dust_dds"))?;
        *factory.get_mut_configuration() = configuration;
        let p = factory
            .create_participant(cfg.domain_id, QosKind::Default, NO_LISTENER, NO_STATUS)
            .map_err(failed(format!("joining domain {}", cfg.domain_id)))?;
        Ok(Self(p))
    }

    fn writer<T: TypeSupport + Send + 'static>(
        &self,
        topic: &str,
        ty: &str,
    ) -> Result<DataWriter<T>, DdsFailure> {
        let t = self
            .0
            .create_topic::<T>(topic, ty, QosKind::Default, NO_LISTENER, NO_STATUS)
            .map_err(failed(format!("creating topic {topic}")))?;
        let publisher = self
            .0
            .create_publisher(QosKind::Default, NO_LISTENER, NO_STATUS)
            .map_err(failed("creating a publisher"))?;
        publisher
            .create_datawriter::<T>(&t, QosKind::Default, NO_LISTENER, NO_STATUS)
            .map_err(failed(format!("creating the writer of {topic}")))
    }

    fn reader<T: TypeSupport + Send + 'static>(
        &self,
        topic: &str,
        ty: &str,
    ) -> Result<DataReader<T>, DdsFailure> {
        let t = self
            .0
            .create_topic::<T>(topic, ty, QosKind::Default, NO_LISTENER, NO_STATUS)
            .map_err(failed(format!("creating topic {topic}")))?;
        let subscriber = self
            .0
            .create_subscriber(QosKind::Default, NO_LISTENER, NO_STATUS)
            .map_err(failed("creating a subscriber"))?;
        subscriber
            .create_datareader::<T>(&t, QosKind::Default, NO_LISTENER, NO_STATUS)
            .map_err(failed(format!("creating the reader of {topic}")))
    }
}

impl Drop for Participant {
    fn drop(&mut self) {
        // Leave the domain cleanly so that peers see the endpoints go.
        let _ = self.0.delete_contained_entities();
        let _ = DomainParticipantFactory::get_instance().delete_participant(&self.0);
    }
}

fn write<T: TypeSupport + Send + 'static>(w: &DataWriter<T>, m: T, topic: &str) -> Result<(), DdsFailure> {
    w.write(m, None).map_err(failed(format!("writing {topic}")))
}

/// The newest sample since the last take, if any (older ones are dropped).
fn take_latest<T: TypeSupport + Send + 'static>(r: &DataReader<T>) -> Option<T> {
    let samples = r.take(64, ANY_SAMPLE_STATE, ANY_VIEW_STATE, ANY_INSTANCE_STATE).ok()?;
    samples.into_iter().rev().find_map(|s| s.data)
}

fn wait_matched(
    what: &str,
    timeout: Duration,
    matched: impl Fn() -> (usize, usize),
) -> Result<(), DdsFailure> {
    let start = Instant::now();
    loop {
        let (w, r) = matched();
        if w > 0 && r > 0 {
            return Ok(());
        }
        if start.elapsed() > timeout {
            return Err(DdsFailure {
                what: format!("waiting {:.1} s for the {what}", timeout.as_secs_f32()),
                message: format!("matched {w} reader(s) of our writer and {r} writer(s) for our reader"),
            });
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn count<T>(v: Result<Vec<T>, impl std::fmt::Debug>) -> usize {
    v.map(|v| v.len()).unwrap_or(0)
}

/// The controller's side: reads the robot's state and the localization, writes commands.
pub struct ControllerEndpoint {
    cmd: DataWriter<LowCmd>,
    state: DataReader<LowState>,
    localization: DataReader<LocalizationMsg>,
    _participant: Participant,
}

impl ControllerEndpoint {
    /// Joins the domain as the controller.
    pub fn open(cfg: &DdsConfig) -> Result<Self, DdsFailure> {
        let p = Participant::join(cfg)?;
        Ok(Self {
            cmd: p.writer(LOW_CMD_TOPIC, LOW_CMD_TYPE)?,
            state: p.reader(LOW_STATE_TOPIC, LOW_STATE_TYPE)?,
            localization: p.reader(LOCALIZATION_TOPIC, LOCALIZATION_TYPE)?,
            _participant: p,
        })
    }

    /// Publishes a command.
    pub fn send_command(&self, m: LowCmd) -> Result<(), DdsFailure> {
        write(&self.cmd, m, LOW_CMD_TOPIC)
    }

    /// The newest state since the last call.
    pub fn take_state(&self) -> Option<LowState> {
        take_latest(&self.state)
    }

    /// The newest localization since the last call.
    pub fn take_localization(&self) -> Option<LocalizationMsg> {
        take_latest(&self.localization)
    }

    /// Waits until the command writer and the state reader have matched the robot.
    pub fn wait_for_robot(&self, timeout: Duration) -> Result<(), DdsFailure> {
        wait_matched("robot", timeout, || {
            (count(self.cmd.get_matched_subscriptions()), count(self.state.get_matched_publications()))
        })
    }
}

/// The robot's side: writes its state and the localization, reads commands.
pub struct RobotEndpoint {
    state: DataWriter<LowState>,
    localization: DataWriter<LocalizationMsg>,
    cmd: DataReader<LowCmd>,
    _participant: Participant,
}

impl RobotEndpoint {
    /// Joins the domain as the robot.
    pub fn open(cfg: &DdsConfig) -> Result<Self, DdsFailure> {
        let p = Participant::join(cfg)?;
        Ok(Self {
            state: p.writer(LOW_STATE_TOPIC, LOW_STATE_TYPE)?,
            localization: p.writer(LOCALIZATION_TOPIC, LOCALIZATION_TYPE)?,
            cmd: p.reader(LOW_CMD_TOPIC, LOW_CMD_TYPE)?,
            _participant: p,
        })
    }

    /// Publishes the robot's state.
    pub fn send_state(&self, m: LowState) -> Result<(), DdsFailure> {
        write(&self.state, m, LOW_STATE_TOPIC)
    }

    /// Publishes a localization.
    pub fn send_localization(&self, m: LocalizationMsg) -> Result<(), DdsFailure> {
        write(&self.localization, m, LOCALIZATION_TOPIC)
    }

    /// The newest command since the last call.
    pub fn take_command(&self) -> Option<LowCmd> {
        take_latest(&self.cmd)
    }

    /// Waits until the state writer and the command reader have matched a controller.
    pub fn wait_for_controller(&self, timeout: Duration) -> Result<(), DdsFailure> {
        wait_matched("controller", timeout, || {
            (count(self.state.get_matched_subscriptions()), count(self.cmd.get_matched_publications()))
        })
    }
}
