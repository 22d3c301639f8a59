#include "dds_options.hpp"

namespace kart::cli {

void add_dds_options(CLI::App& app, dds::DdsOptions& o) {
  app.add_option("--dds-profiles", o.profiles_file,
                 "Fast DDS XML profiles file (default: $FASTRTPS_DEFAULT_PROFILES_FILE, else profiles/dds/single_host.xml)");
  app.add_option("--dds-participant-profile", o.participant_profile, "participant profile name in that file")
      ->capture_default_str();
  app.add_option("--domain", o.domain_id, "DDS domain id (default: $KART_DOMAIN_ID, $ROS_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--dds-interface", o.interface_name, "network interface for the multi-host profiles (e.g. eth0)");
  app.add_option("--discovery-server", o.discovery_server, "HOST:PORT of a Fast DDS discovery server");
  app.add_option("--dds-security", o.security_dir,
                 "DDS Security: folder made by scripts/make-security (default: $KART_DDS_SECURITY; the profile "
                 "defaults to profiles/dds/secure_single_host.xml)");
  app.add_option("--dds-identity", o.identity,
                 "security identity in that folder (default: the participant's role: driver, perception, planner, "
                 "sim; tools for request and topic)");
}

}  // namespace kart::cli
