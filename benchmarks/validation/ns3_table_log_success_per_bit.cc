// ln(chunk success) per bit of ns-3.37's TableBasedErrorRateModel for the 10 MHz OFDM modes, SINR -5..30 dB
// (1910-bit and 24-bit chunks): radio_models/ns3_table_log_success_per_bit.txt is its output.
//   apt-get install libns3-dev libgsl-dev
//   g++ -std=c++17 ns3_table_log_success_per_bit.cc -o tab $(pkg-config --cflags --libs ns3-core ns3-wifi) && ./tab
#include "ns3/core-module.h"
#include "ns3/wifi-module.h"
#include <cstdio>
using namespace ns3;
int main() {
  Ptr<TableBasedErrorRateModel> m = CreateObject<TableBasedErrorRateModel>();
  const char* modes[] = {"OfdmRate3MbpsBW10MHz", "OfdmRate4_5MbpsBW10MHz", "OfdmRate6MbpsBW10MHz", "OfdmRate9MbpsBW10MHz",
                         "OfdmRate12MbpsBW10MHz", "OfdmRate18MbpsBW10MHz", "OfdmRate24MbpsBW10MHz", "OfdmRate27MbpsBW10MHz"};
  double rates[] = {3, 4.5, 6, 9, 12, 18, 24, 27};
  const int bits = 1910;
  for (int i = 0; i < 8; i++) {
    WifiMode mode(modes[i]);
    WifiTxVector tx; tx.SetMode(mode); tx.SetChannelWidth(10);
    for (int k = 0; k <= 700; k++) {
      double snr_db = -5.0 + 0.05 * k;
      double p = m->GetChunkSuccessRate(mode, tx, std::pow(10.0, snr_db / 10.0), bits);
      double q = m->GetChunkSuccessRate(mode, tx, std::pow(10.0, snr_db / 10.0), 24);
      printf("%g %.2f %.17g %.17g\n", rates[i], snr_db, p > 0 ? std::log(p) / bits : -1e300,
             q > 0 ? std::log(q) / 24 : -1e300);
    }
  }
  return 0;
}
