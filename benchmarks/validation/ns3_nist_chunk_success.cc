// Prints ns-3.37 NistErrorRateModel chunk success rates for the 10 MHz OFDM modes: rate (Mb/s), SINR (dB),
// bits, success probability; tests/unit/radio_models/data/ns3_nist_chunk_success.txt is its output.
//   apt-get install libns3-dev libgsl-dev
//   g++ -std=c++17 ns3_nist_chunk_success.cc -o nist $(pkg-config --cflags --libs ns3-core ns3-wifi) && ./nist
#include "ns3/core-module.h"
#include "ns3/wifi-module.h"
#include <cstdio>
using namespace ns3;
int main() {
  Ptr<NistErrorRateModel> m = CreateObject<NistErrorRateModel>();
  const char* modes[] = {"OfdmRate3MbpsBW10MHz", "OfdmRate4_5MbpsBW10MHz", "OfdmRate6MbpsBW10MHz", "OfdmRate9MbpsBW10MHz",
                         "OfdmRate12MbpsBW10MHz", "OfdmRate18MbpsBW10MHz", "OfdmRate24MbpsBW10MHz", "OfdmRate27MbpsBW10MHz"};
  double rates[] = {3, 4.5, 6, 9, 12, 18, 24, 27};
  for (int i = 0; i < 8; i++) {
    WifiMode mode(modes[i]);
    WifiTxVector tx; tx.SetMode(mode); tx.SetChannelWidth(10);
    for (double snr_db = -2.0; snr_db <= 26.0; snr_db += 0.5) {
      for (int bits : {24, 500, 1910}) {
        double snr = std::pow(10.0, snr_db / 10.0);
        double p = m->GetChunkSuccessRate(mode, tx, snr, bits);
        printf("%g %g %d %.17g\n", rates[i], snr_db, bits, p);
      }
    }
  }
  return 0;
}
