/* USART0 at 115200 baud (U2X, UBRR = 16, as the Arduino bootloader uses), interrupt-driven
 * receive into a ring buffer, blocking transmit. */
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/wdt.h>
#include "rig.h"

#define RX_SIZE 128u
static volatile uint8_t rx[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;

void uart_init(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = 16;
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);      /* 8N1 */
}

ISR(USART_RX_vect)
{
    uint8_t c = UDR0;
    uint8_t next = (uint8_t)((rx_head + 1u) % RX_SIZE);
    if (next != rx_tail) {                  /* a full buffer drops bytes: the line then fails its checksum */
        rx[rx_head] = c;
        rx_head = next;
    }
}

int16_t uart_getc(void)
{
    if (rx_tail == rx_head) return -1;
    uint8_t c = rx[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1u) % RX_SIZE);
    return c;
}

void uart_puts(const char *s)
{
    while (*s) {
        while (!(UCSR0A & _BV(UDRE0))) wdt_reset();
        UDR0 = (uint8_t)*s++;
    }
}

uint8_t uart_getc_pending(void) { return rx_tail != rx_head; }
