// ns-3.37 IEEE 802.11p broadcast on a straight road: PDR against sender-receiver distance, the scenario of
// ../shared/reference/ns3-3.37-80211p/ (its README) with the vehicle count and loss model as arguments.
//   3219 m road, 3 lanes at y = 0, 3.2, 6.4 m, antennas at z = 1.5 m; N vehicles, x ~ U[0, 3219], lane
//   uniform, speed U[25, 33] m/s (ConstantVelocityMobilityModel, no wrap-around). Each vehicle hands its
//   WifiNetDevice a 200 B packet every 100 ms from a first time U[0, 100 ms) (no IP/UDP: LLC/SNAP 8 +
//   MAC 24 + FCS 4 -> 236 B on air); Wifi80211pHelper + NqosWaveMacHelper (OcbWifiMac, non-QoS DCF),
//   YansWifiPhy on channel 178 (10 MHz), OfdmRate6MbpsBW10MHz for data and broadcast, 20 dBm, noise
//   figure 7 dB, TableBasedErrorRateModel, ThresholdPreambleDetectionModel (defaults), RxSensitivity
//   -101 dBm, CcaSensitivity -82 dBm, no frame capture model.
//   --loss=tworay                TwoRayGround f = 5.89 GHz, ht = hr = 1.5 m (Friis below ~555 m)
//   --loss=logdistance_nakagami  LogDistance (exponent --exponent, 47.85 dB at 1 m) + Nakagami
//                                (m0 1.5 below 80 m, m1 0.75 to 200 m, m2 0.75 beyond)
// Counting (the reference README): packets generated before --warmup are not counted; each counted
// packet adds every other vehicle to `potential` in the 50 m bin of its distance at send time, and each
// reception at a receiver's protocol handler (what a packet socket would see) adds to `received` in the
// bin of the distance at reception time. Writes the reference JSON shape to --out.
//
//   apt-get install libns3-dev libgsl-dev
//   g++ -O2 -std=c++17 ns3_road.cc -o ns3_road $(pkg-config --cflags --libs ns3-core ns3-network \
//       ns3-mobility ns3-propagation ns3-wifi ns3-wave)
//   ./ns3_road --vehicles=100 --loss=tworay --seed=1 --duration=20 --out=tworay_n100_seed1.json
//   --placements=FILE            the vehicles' x (m), lane (0-2) and speed (m/s), one "x lane speed" line each,
//                                instead of the drawn ones (the draws are still made, so start times and fading
//                                streams stay those of --seed): desim's twin's own placements
//                                (../validation/ns3_pdr.py --write-placements), for a comparison on the same road
#include "ns3/core-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"
#include "ns3/propagation-module.h"
#include "ns3/wave-module.h"
#include "ns3/wifi-module.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

using namespace ns3;

namespace {

const double kRoadM = 3219.0;
const double kLaneY[3] = {0.0, 3.2, 6.4};
const double kAntennaM = 1.5;
const double kBinM = 50.0;
const int kBins = 20;  // 0 .. 1000 m, as the reference files
const uint32_t kPayload = 200;
const uint16_t kProtocol = 0x88DC;  // WSMP ethertype: LLC/SNAP carries it
const double kPeriodS = 0.1;

struct Sent {
  uint32_t sender;
  bool counted;
};

NodeContainer g_nodes;
std::vector<Ptr<NetDevice>> g_devices;
std::map<Address, uint32_t> g_index_of_mac;
std::unordered_map<uint64_t, Sent> g_sent;  // packet uid -> sender, counted
std::vector<uint64_t> g_potential(kBins, 0), g_received(kBins, 0);
uint64_t g_tx_counted = 0, g_rx_counted = 0;
std::map<std::string, uint64_t> g_drops;
double g_warmup_s = 1.0, g_duration_s = 20.0;
std::map<uint32_t, uint64_t> g_frame_bytes;  // on-air PSDU size (MAC header + FCS included) -> frames

double Distance(uint32_t a, uint32_t b) {
  return g_nodes.Get(a)->GetObject<MobilityModel>()->GetDistanceFrom(
      g_nodes.Get(b)->GetObject<MobilityModel>());
}

void Send(uint32_t i) {
  const double now = Simulator::Now().GetSeconds();
  Ptr<Packet> p = Create<Packet>(kPayload);
  const bool counted = now >= g_warmup_s;
  g_sent[p->GetUid()] = {i, counted};
  if (counted) {
    g_tx_counted++;
    for (uint32_t j = 0; j < g_nodes.GetN(); j++) {
      if (j == i) continue;
      const int bin = static_cast<int>(std::floor(Distance(i, j) / kBinM));
      if (bin < kBins) g_potential[bin]++;
    }
  }
  g_devices[i]->Send(p, Mac48Address::GetBroadcast(), kProtocol);
  if (now + kPeriodS < g_duration_s) Simulator::Schedule(Seconds(kPeriodS), &Send, i);
}

void Receive(Ptr<NetDevice> device, Ptr<const Packet> p, uint16_t, const Address& from, const Address&,
             NetDevice::PacketType) {
  auto it = g_sent.find(p->GetUid());
  NS_ABORT_MSG_IF(it == g_sent.end(), "received a packet nobody sent");
  NS_ABORT_MSG_IF(g_index_of_mac.at(from) != it->second.sender, "sender mismatch");
  if (!it->second.counted) return;
  g_rx_counted++;
  const int bin = static_cast<int>(std::floor(Distance(it->second.sender, device->GetNode()->GetId()) / kBinM));
  if (bin < kBins) g_received[bin]++;
}

void RxDrop(Ptr<const Packet> p, WifiPhyRxfailureReason reason) {
  auto it = g_sent.find(p->GetUid());
  if (it != g_sent.end() && !it->second.counted) return;  // count drops of counted packets only
  std::ostringstream s;
  s << reason;
  g_drops[s.str()]++;
}

void TxBegin(Ptr<const Packet> p, double) { g_frame_bytes[p->GetSize()]++; }

}  // namespace

int main(int argc, char** argv) {
  uint32_t vehicles = 100, seed = 1;
  std::string loss = "tworay", out = "ns3_road.json";
  double exponent = 2.0, rx_sensitivity_dbm = -101.0, cca_sensitivity_dbm = -82.0;
  CommandLine cmd(__FILE__);
  cmd.AddValue("vehicles", "number of vehicles", vehicles);
  cmd.AddValue("loss", "tworay | logdistance_nakagami", loss);
  cmd.AddValue("exponent", "LogDistance exponent (logdistance_nakagami)", exponent);
  cmd.AddValue("seed", "RngRun", seed);
  cmd.AddValue("duration", "simulated seconds", g_duration_s);
  cmd.AddValue("warmup", "packets generated before this time (s) are not counted", g_warmup_s);
  cmd.AddValue("out", "output JSON file", out);
  std::string placements;
  cmd.AddValue("placements", "file of 'x lane speed' lines, one per vehicle (default: drawn)", placements);
  cmd.AddValue("rxSensitivity", "WifiPhy RxSensitivity (dBm; diagnostics only, the references use -101)",
               rx_sensitivity_dbm);
  cmd.AddValue("ccaSensitivity", "WifiPhy CcaSensitivity (dBm; diagnostics only, the references use -82)",
               cca_sensitivity_dbm);
  cmd.Parse(argc, argv);
  NS_ABORT_MSG_IF(loss != "tworay" && loss != "logdistance_nakagami", "unknown --loss " << loss);
  RngSeedManager::SetSeed(1);
  RngSeedManager::SetRun(seed);
  const auto wall0 = std::chrono::steady_clock::now();

  g_nodes.Create(vehicles);
  MobilityHelper mobility;
  mobility.SetMobilityModel("ns3::ConstantVelocityMobilityModel");
  mobility.Install(g_nodes);
  Ptr<UniformRandomVariable> u = CreateObject<UniformRandomVariable>();
  u->SetStream(1);  // placements depend on RngRun only
  std::vector<double> start_s(vehicles);
  FILE* given = placements.empty() ? nullptr : fopen(placements.c_str(), "r");
  NS_ABORT_MSG_IF(!placements.empty() && !given, "cannot read --placements " << placements);
  for (uint32_t i = 0; i < vehicles; i++) {
    double x = u->GetValue(0.0, kRoadM);
    int lane = static_cast<int>(u->GetInteger(0, 2));
    double v = u->GetValue(25.0, 33.0);
    if (given) {
      NS_ABORT_MSG_IF(fscanf(given, "%lf %d %lf", &x, &lane, &v) != 3 || lane < 0 || lane > 2,
                      "--placements: expected " << vehicles << " lines of 'x lane(0-2) speed'");
    }
    start_s[i] = u->GetValue(0.0, kPeriodS);
    auto m = g_nodes.Get(i)->GetObject<ConstantVelocityMobilityModel>();
    m->SetPosition(Vector(x, kLaneY[lane], kAntennaM));
    m->SetVelocity(Vector(v, 0.0, 0.0));
  }
  if (given) fclose(given);

  YansWifiChannelHelper channel;
  channel.SetPropagationDelay("ns3::ConstantSpeedPropagationDelayModel");
  char detail[256];
  if (loss == "tworay") {
    channel.AddPropagationLoss("ns3::TwoRayGroundPropagationLossModel", "Frequency", DoubleValue(5.89e9),
                               "HeightAboveZ", DoubleValue(0.0), "SystemLoss", DoubleValue(1.0));
    snprintf(detail, sizeof detail, "TwoRayGround f=%g ht=hr=%g", 5.89e9, kAntennaM);
  } else {
    channel.AddPropagationLoss("ns3::LogDistancePropagationLossModel", "Exponent", DoubleValue(exponent),
                               "ReferenceDistance", DoubleValue(1.0), "ReferenceLoss", DoubleValue(47.85));
    channel.AddPropagationLoss("ns3::NakagamiPropagationLossModel", "Distance1", DoubleValue(80.0),
                               "Distance2", DoubleValue(200.0), "m0", DoubleValue(1.5), "m1",
                               DoubleValue(0.75), "m2", DoubleValue(0.75));
    snprintf(detail, sizeof detail,
             "LogDistance n=%g L0(1m)=47.850 + Nakagami(d1=80,d2=200,m0=1.5,m1=0.75,m2=0.75)", exponent);
  }
  YansWifiPhyHelper phy;
  Ptr<YansWifiChannel> ch = channel.Create();
  phy.SetChannel(ch);
  phy.Set("ChannelSettings", StringValue("{178, 10, BAND_5GHZ, 0}"));
  phy.Set("TxPowerStart", DoubleValue(20.0));
  phy.Set("TxPowerEnd", DoubleValue(20.0));
  phy.Set("RxNoiseFigure", DoubleValue(7.0));
  phy.Set("RxSensitivity", DoubleValue(rx_sensitivity_dbm));
  phy.Set("CcaSensitivity", DoubleValue(cca_sensitivity_dbm));
  phy.SetErrorRateModel("ns3::TableBasedErrorRateModel");
  phy.SetPreambleDetectionModel("ns3::ThresholdPreambleDetectionModel");
  NqosWaveMacHelper mac = NqosWaveMacHelper::Default();
  Wifi80211pHelper wifi = Wifi80211pHelper::Default();
  const std::string mode = "OfdmRate6MbpsBW10MHz";
  wifi.SetRemoteStationManager("ns3::ConstantRateWifiManager", "DataMode", StringValue(mode), "ControlMode",
                               StringValue(mode), "NonUnicastMode", StringValue(mode));
  NetDeviceContainer devices = wifi.Install(phy, mac, g_nodes);
  channel.AssignStreams(ch, 100);  // Nakagami draws

  for (uint32_t i = 0; i < vehicles; i++) {
    g_devices.push_back(devices.Get(i));
    g_index_of_mac[devices.Get(i)->GetAddress()] = i;
    g_nodes.Get(i)->RegisterProtocolHandler(MakeCallback(&Receive), kProtocol, devices.Get(i));
    Simulator::Schedule(Seconds(start_s[i]), &Send, i);
  }
  Config::ConnectWithoutContext("/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/PhyRxDrop",
                                MakeCallback(&RxDrop));
  Config::ConnectWithoutContext("/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/PhyTxBegin",
                                MakeCallback(&TxBegin));

  Simulator::Stop(Seconds(g_duration_s));
  Simulator::Run();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  Ptr<WifiPhy> p0 = DynamicCast<WifiNetDevice>(devices.Get(0))->GetPhy();
  Ptr<ThresholdPreambleDetectionModel> pd = CreateObject<ThresholdPreambleDetectionModel>();
  DoubleValue min_rssi, threshold;
  pd->GetAttribute("MinimumRssi", min_rssi);
  pd->GetAttribute("Threshold", threshold);
  Ptr<WifiRemoteStationManager> rsm = DynamicCast<WifiNetDevice>(devices.Get(0))->GetRemoteStationManager();
  WifiModeValue nonunicast;
  rsm->GetAttribute("NonUnicastMode", nonunicast);

  FILE* f = fopen(out.c_str(), "w");
  NS_ABORT_MSG_IF(!f, "cannot write " << out);
  fprintf(f, "{\n \"n_vehicles\": %u,\n \"sim_time_s\": %g,\n \"warmup_s\": %g,\n \"payload_bytes\": %u,\n",
          vehicles, g_duration_s, g_warmup_s, kPayload);
  fprintf(f, " \"loss_model\": \"%s\",\n \"loss_model_detail\": \"%s\",\n", loss.c_str(), detail);
  fprintf(f, " \"mode\": \"continuous\",\n \"seed\": %u,\n \"tx_power_dbm\": %g,\n", seed, p0->GetTxPowerStart());
  fprintf(f, " \"phy_channel\": %u,\n \"phy_freq_mhz\": %u,\n \"phy_width_mhz\": %u,\n", p0->GetChannelNumber(),
          p0->GetFrequency(), p0->GetChannelWidth());
  fprintf(f, " \"phy_tx_mode\": \"%s\",\n \"error_model\": \"ns3::TableBasedErrorRateModel\",\n",
          nonunicast.Get().GetUniqueName().c_str());
  fprintf(f,
          " \"preamble_detection\": {\n  \"model\": \"ThresholdPreambleDetectionModel\",\n  \"min_rssi_dbm\": %.1f,\n"
          "  \"threshold_db\": %.1f\n },\n",
          min_rssi.Get(), threshold.Get());
  fprintf(f, " \"rx_sensitivity_dbm\": %g,\n \"cca_sensitivity_dbm\": %g,\n", p0->GetRxSensitivity(),
          p0->GetCcaSensitivityThreshold());
  fprintf(f, " \"tx_packets\": %lu,\n \"rx_packets\": %lu,\n \"phy_rx_drops\": {", g_tx_counted, g_rx_counted);
  const char* sep = "";
  for (const auto& [reason, n] : g_drops) {
    fprintf(f, "%s\n  \"%s\": %lu", sep, reason.c_str(), n);
    sep = ",";
  }
  fprintf(f, "\n },\n \"frame_bytes_on_air\": {");
  sep = "";
  for (const auto& [bytes, n] : g_frame_bytes) {
    fprintf(f, "%s\"%u\": %lu", sep, bytes, n);
    sep = ", ";
  }
  fprintf(f, "},\n \"pdr_by_distance\": [");
  for (int b = 0; b < kBins; b++) {
    const double pdr = g_potential[b] ? static_cast<double>(g_received[b]) / g_potential[b] : 0.0;
    fprintf(f,
            "%s\n  {\n   \"bin_start_m\": %d,\n   \"bin_end_m\": %d,\n   \"potential\": %lu,\n   \"received\": %lu,\n"
            "   \"pdr\": %.6g\n  }",
            b ? "," : "", static_cast<int>(b * kBinM), static_cast<int>((b + 1) * kBinM), g_potential[b],
            g_received[b], pdr);
  }
  fprintf(f, "\n ]\n}\n");
  fclose(f);
  Simulator::Destroy();
  printf("%s: %lu tx, %lu rx, %.1f s wall\n", out.c_str(), g_tx_counted, g_rx_counted, wall_s);
  return 0;
}
